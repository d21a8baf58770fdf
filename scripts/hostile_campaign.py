#!/usr/bin/env python3
"""The reliability campaign of docs/reliability.md: malformed scenario files, bad command
lines, random toio notifications and kills of running and resuming jobs, through the
`sph-swarm` binary; prints the counts per kind: tried / clear error / crash / hang / wrong,
and checkpoints lost.

    python3 scripts/hostile_campaign.py [--bin target/debug/sph-swarm] [--notifications 2000]

An outcome is a *clear error* when the run exits 1 with an `error:` line and no panic, a
*crash* when it dies by a signal, aborts (134) or panics (101), a *hang* when it outlives its
timeout, and *wrong* when it succeeds although the input is invalid. Random notifications
count as clear when they exit 0 or 1 without a panic (most random bytes are invalid).
"""

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BASE = """name = "h"
time_limit = 1.0
field = { width = 0.9, height = 0.9 }
start = { min = [0.05, 0.35], max = [0.25, 0.55] }
goal = { point = [0.75, 0.45] }
"""

# (description, replacement text) pairs: each is invalid and must be refused.
SCENARIO_MUTATIONS = [
    ("extra start element", BASE.replace("min = [0.05, 0.35]", "min = [0.05, 0.35, 0.1]")),
    ("extra goal elements", BASE.replace("point = [0.75, 0.45]", 'point = [0.75, 0.45, 99.0, "junk"]')),
    ("short goal", BASE.replace("point = [0.75, 0.45]", "point = [0.75]")),
    ("goal outside", BASE.replace("point = [0.75, 0.45]", "point = [1.75, 0.45]")),
    ("goal NaN", BASE.replace("point = [0.75, 0.45]", "point = [nan, 0.45]")),
    ("width 0", BASE.replace("width = 0.9", "width = 0.0")),
    ("width negative", BASE.replace("width = 0.9", "width = -1.0")),
    ("width inf", BASE.replace("width = 0.9", "width = inf")),
    ("time limit 1e12", BASE.replace("time_limit = 1.0", "time_limit = 1e12")),
    ("time limit 0", BASE.replace("time_limit = 1.0", "time_limit = 0.0")),
    ("time limit string", BASE.replace("time_limit = 1.0", 'time_limit = "long"')),
    ("unknown key", BASE + "colour = 3\n"),
    ("unknown table", BASE + "[weather]\nrain = true\n"),
    ("count 0", BASE + "[robots]\ncount = 0\n"),
    ("count negative", BASE + "[robots]\ncount = -3\n"),
    ("count 1e9", BASE + "[robots]\ncount = 1000000000\n"),
    ("count 1e5 tiny spacing", BASE + "[robots]\ncount = 100000\nmin_spacing = 0.0001\n"),
    ("spacing below diameter", BASE + "[robots]\nmin_spacing = 0.01\n"),
    ("spacing 0", BASE + "[robots]\nmin_spacing = 0.0\n"),
    ("count too many for start", BASE + "[robots]\ncount = 200\n"),
    ("unknown profile", BASE + '[robots]\nprofile = "roomba"\n'),
    ("negative latency", BASE + "[robots]\nnominal_latency = -0.1\n"),
    ("substeps 0", BASE + "[physics]\nsubsteps = 0\n"),
    ("substeps huge", BASE + "[physics]\nsubsteps = 4000000000\n"),
    ("restitution 2", BASE + "[physics]\nrestitution = 2.0\n"),
    ("friction negative", BASE + "[physics]\nfriction = -1.0\n"),
    ("mass 0", BASE + "[physics]\nrobot_mass = 0.0\n"),
    ("circle radius 0", BASE + '[[obstacles]]\ntype = "circle"\ncentre = [0.5, 0.2]\nradius = 0.0\n'),
    ("circle extra", BASE + '[[obstacles]]\ntype = "circle"\ncentre = [0.5, 0.2, 1.0]\nradius = 0.05\n'),
    ("circle on start", BASE + '[[obstacles]]\ntype = "circle"\ncentre = [0.15, 0.45]\nradius = 0.05\n'),
    ("circle on goal", BASE + '[[obstacles]]\ntype = "circle"\ncentre = [0.75, 0.45]\nradius = 0.05\n'),
    ("box size negative", BASE + '[[obstacles]]\ntype = "box"\ncentre = [0.5, 0.2]\nsize = [-0.1, 0.1]\n'),
    ("box angle inf", BASE + '[[obstacles]]\ntype = "box"\ncentre = [0.5, 0.2]\nsize = [0.1, 0.1]\nangle_deg = inf\n'),
    ("unknown obstacle", BASE + '[[obstacles]]\ntype = "blob"\ncentre = [0.5, 0.2]\n'),
    ("polygon 2 points", BASE + '[[obstacles]]\ntype = "polygon"\npoints = [[0.5, 0.1], [0.6, 0.1]]\n'),
    ("polygon concave", BASE + '[[obstacles]]\ntype = "polygon"\npoints = [[0.4, 0.1], [0.6, 0.1], [0.5, 0.15], [0.5, 0.25]]\n'),
    ("polygon pentagram", BASE + '[[obstacles]]\ntype = "polygon"\npoints = [[0.63, 0.2], [0.4853, 0.247], [0.5753, 0.123], [0.5753, 0.277], [0.4853, 0.153]]\n'),
    ("polygon collinear", BASE + '[[obstacles]]\ntype = "polygon"\npoints = [[0.4, 0.1], [0.5, 0.1], [0.6, 0.1]]\n'),
    ("chain 1 point", BASE + '[[obstacles]]\ntype = "chain"\npoints = [[0.4, 0.1]]\nthickness = 0.01\n'),
    ("chain repeated point", BASE + '[[obstacles]]\ntype = "chain"\npoints = [[0.4, 0.1], [0.4, 0.1]]\nthickness = 0.01\n'),
    ("chain thickness 0", BASE + '[[obstacles]]\ntype = "chain"\npoints = [[0.4, 0.1], [0.5, 0.1]]\nthickness = 0.0\n'),
    ("unknown controller table", BASE + "[controllers.magic]\nh = 1.0\n"),
    ("bad controller param", BASE + '[controllers.sph-obs]\nh = "wide"\n'),
    ("unknown controller param", BASE + "[controllers.sph-obs]\nwidth = 1.0\n"),
    ("goal radius tiny for count", BASE.replace("point = [0.75, 0.45]", "point = [0.75, 0.45], radius = 0.01")),
    ("syntax error", BASE + "[[obstacles]\n"),
    ("not toml", "\x00\x01binary"),
    ("empty", ""),
    ("too many obstacles", BASE + "".join(
        f'[[obstacles]]\ntype = "circle"\ncentre = [{0.4 + (k % 100) * 0.004:.4f}, {0.05 + (k // 100) * 0.0002:.5f}]\nradius = 0.001\n'
        for k in range(100_001))),
]

# Bad command lines (arguments after the binary): each must be refused.
def bad_command_lines(tmp: Path) -> list[list[str]]:
    run = ["run", "--scenario", "entry", "--controller", "sph-obs"]
    d = str(tmp)
    return [
        run + ["--trials", "0"],
        run + ["--trials", "-1"],
        run + ["--trials", "1000000000"],
        run + ["--trials", "abc"],
        run + ["--seed", "18446744073709551615", "--trials", "2"],
        run + ["--seed", "18446744073709551616"],
        run + ["--seed", "-1"],
        run + ["--friction", "-1"],
        run + ["--friction", "nan"],
        run + ["--latency", "-0.1"],
        run + ["--nominal-latency=-0.1"],
        run + ["--latency", "inf"],
        run + ["--substeps", "0"],
        run + ["--threads", "0"],
        run + ["--profile", "roomba"],
        run + ["--json", d],
        run + ["--json", "/nonexistent-dir/x.json"],
        run + ["--plot", "fig.pdf"],
        run + ["--plot", d],
        run + ["--resume"],
        ["run", "--scenario", "nope", "--controller", "sph-obs"],
        ["run", "--scenario", "entry", "--controller", "magic"],
        ["run", "--scenario", "/nonexistent/f.toml", "--controller", "bound"],
        ["table", "--trials", "0"],
        ["table", "--controllers", "magic"],
        ["table", "--scenarios", "nope"],
        ["table", "--plots", str(tmp / "file.txt")],
        ["bench", "--robots", "0"],
        ["bench", "--robots", "10000000"],
        ["bench", "--threads", "0"],
        ["bench", "--controller", "magic"],
        ["bench", "--plot", "x.txt"],
        ["scenarios", "--check", "/nonexistent/f.toml"],
        ["params", "--controller", "magic"],
        ["toio", "decode", "wheel", "01"],
        ["toio", "decode", "id", "zz"],
        ["toio", "decode", "id"],
        ["toio", "encode", "{not json"],
        ["fields", "generate", "--family", "blob", "--count", "1", "--out", d],
        ["nonsense"],
    ]


def classify(proc: "subprocess.CompletedProcess[bytes] | None", expect_error: bool) -> str:
    if proc is None:
        return "hang"
    err = proc.stderr.decode(errors="replace")
    code = proc.returncode
    if code < 0 or code in (101, 134, 139) or "panicked" in err:
        return "crash"
    if code == 0:
        return "wrong" if expect_error else "clear"
    # clap's usage errors exit 2; ours exit 1 with "error:".
    return "clear" if code in (1, 2) and "error" in err.lower() else "crash"


def run(binary: str, args: list[str], timeout: float, cwd: Path) -> "subprocess.CompletedProcess[bytes] | None":
    try:
        return subprocess.run([binary, *args], capture_output=True, timeout=timeout, cwd=cwd)
    except subprocess.TimeoutExpired:
        return None


def count(name: str, outcomes: list[str], table: dict[str, dict[str, int]]) -> None:
    row = {k: outcomes.count(k) for k in ("clear", "crash", "hang", "wrong")}
    row["tried"] = len(outcomes)
    table[name] = row


def kills(binary: str, tmp: Path, n: int) -> tuple[int, int]:
    """`n` kill -9 in the first milliseconds of `run --resume`; returns (tries, lost)."""
    scen = tmp / "short.toml"
    scen.write_text(BASE)
    out = tmp / "k.json"
    cp = Path(str(out) + ".partial.jsonl")
    args = [binary, "run", "--scenario", str(scen), "--controller", "bound", "--trials", "400",
            "--threads", "1", "--json", str(out)]
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while (not cp.exists() or len(cp.read_text().splitlines()) < 5) and time.time() - t0 < 300:
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    p.wait()
    kept = len(cp.read_text().splitlines()) - 1
    lost = 0
    rng = random.Random(1)
    for _ in range(n):
        p = subprocess.Popen(args + ["--resume"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.0, 0.015))
        p.kill()
        p.wait()
        lines = cp.read_text().splitlines() if cp.exists() else []
        whole = 0
        for line in lines[1:]:
            try:
                json.loads(line)
                whole += 1
            except ValueError:
                pass
        if whole < kept:
            lost += 1
        kept = max(kept, whole)
    return n, lost


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=str(Path(__file__).resolve().parent.parent / "target/debug/sph-swarm"))
    ap.add_argument("--notifications", type=int, default=2000)
    ap.add_argument("--kills", type=int, default=60)
    ap.add_argument("--timeout", type=float, default=60.0)
    a = ap.parse_args()
    table: dict[str, dict[str, int]] = {}
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        (tmp / "file.txt").write_text("x")
        outcomes = []
        for k, (what, text) in enumerate(SCENARIO_MUTATIONS):
            f = tmp / f"s{k}.toml"
            f.write_text(text)
            o = classify(run(a.bin, ["scenarios", "--check", str(f)], a.timeout, tmp), True)
            if o != "clear":
                print(f"scenario `{what}`: {o}", file=sys.stderr)
            outcomes.append(o)
        count("malformed scenario files (scenarios --check)", outcomes, table)
        outcomes = []
        for args in bad_command_lines(tmp):
            o = classify(run(a.bin, args, a.timeout, tmp), True)
            if o != "clear":
                print(f"command line {args}: {o}", file=sys.stderr)
            outcomes.append(o)
        count("bad command lines", outcomes, table)
        rng = random.Random(0)
        chars = ["id", "motor", "sensor", "button", "battery", "configuration", "light", "sound"]
        outcomes = []
        for _ in range(a.notifications):
            n = rng.randint(0, 20)
            data = [f"{rng.randrange(256):02X}" for _ in range(n)]
            ch = rng.choice(chars)
            o = classify(run(a.bin, ["toio", "decode", ch, *data] if data else ["toio", "decode", ch, "00"],
                             a.timeout, tmp), False)
            outcomes.append(o)
        count("random notifications (toio decode)", outcomes, table)
        tries, lost = kills(a.bin, tmp, a.kills)
    print("| inputs | tried | clear error | crash | hang | wrong |")
    print("|---|---|---|---|---|---|")
    for name, r in table.items():
        print(f"| {name} | {r['tried']} | {r['clear']} | {r['crash']} | {r['hang']} | {r['wrong']} |")
    print(f"\nkill -9 during `run --resume`: {tries} tries, checkpoints lost: {lost}")
    bad = sum(r["crash"] + r["hang"] + r["wrong"] for r in table.values()) + lost
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
