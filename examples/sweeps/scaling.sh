#!/usr/bin/env bash
# Trials per second of one sweep (examples/sweeps/link.toml, 384 trials) with 1 and 2 local Ray
# workers, and on a two-node cluster on 127.0.0.1 (a head and a second node started with
# `ray start --num-cpus 1`). Each run goes into a fresh folder; the figure is `trials_per_s`
# of --stats (from the first task submitted to the last batch written: Ray's start and the
# plan's pilot excluded). docs/sweeps.md, "Scaling".
#   examples/sweeps/scaling.sh [PYTHON]     (PYTHON: the interpreter with sph-swarm[sweep])
set -euo pipefail
cd "$(dirname "$0")/../.."
py="${1:-.venv/bin/python}"
ray="$(dirname "$py")/ray"
out="$(mktemp -d)"
export RAY_USAGE_STATS_ENABLED=0
for w in 1 2; do
  "$py" -m sph_swarm.sweep examples/sweeps/link.toml --out "$out/local-$w" --workers "$w" --no-progress --stats "$out/local-$w.json"
  echo "local, $w worker(s): $("$py" -c "import json,sys;print(round(json.load(open(sys.argv[1]))['trials_per_s'],1))" "$out/local-$w.json") trials/s"
done
# Two nodes on this host, each one CPU, with a token of their own (Ray's token authentication).
export RAY_AUTH_MODE=token RAY_AUTH_TOKEN_PATH="$out/token"
"$py" -c "import secrets;print(secrets.token_hex(32),end='')" > "$out/token"
port="$("$py" -c "import socket;s=socket.socket();s.bind(('127.0.0.1',0));print(s.getsockname()[1])")"
tmp="$(mktemp -d /tmp/ray-XXXX)"
common=(--num-cpus 1 --block --disable-usage-stats --node-ip-address 127.0.0.1)
setsid "$ray" start --head --port "$port" --include-dashboard false --temp-dir "$tmp" "${common[@]}" >"$out/head.log" 2>&1 &
head=$!
trap 'kill -TERM -- -$head ${node:+-$node} 2>/dev/null || true' EXIT
until "$ray" health-check --address "127.0.0.1:$port" >/dev/null 2>&1; do sleep 1; done
setsid "$ray" start --address "127.0.0.1:$port" "${common[@]}" >"$out/node.log" 2>&1 &
node=$!
"$py" -c "import ray,sys,time
ray.init(address=sys.argv[1])
while len([n for n in ray.nodes() if n['Alive']]) < 2: time.sleep(0.5)" "127.0.0.1:$port"
"$py" -m sph_swarm.sweep examples/sweeps/link.toml --out "$out/cluster" --address "127.0.0.1:$port" --no-progress --stats "$out/cluster.json"
echo "cluster, 2 nodes x 1 CPU: $("$py" -c "import json,sys;d=json.load(open(sys.argv[1]));print(round(d['trials_per_s'],1), 'trials/s on', len(d['nodes']), 'nodes')" "$out/cluster.json")"
