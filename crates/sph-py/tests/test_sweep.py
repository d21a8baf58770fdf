"""The sweep package (docs/sweeps.md): the sweep file's checks, a local Ray sweep into the
Parquet dataset, resume, equality with the command line, and a two-node Ray cluster on
127.0.0.1. Ray runs in subprocesses (`python -m sph_swarm.sweep`), as a user runs it."""

from __future__ import annotations

import json
import os
import pathlib
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from typing import Any

import pytest

import sph_swarm
from sph_swarm.sweep import SweepError, parse
from sph_swarm.sweep.plan import make_plan

pytest.importorskip("pyarrow", reason="the sweep extra: pip install './crates/sph-py[sweep]'")
pytest.importorskip("ray", reason="the sweep extra: pip install './crates/sph-py[sweep]'")

from sph_swarm.sweep import read  # noqa: E402

ENV = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", PYTHONWARNINGS="ignore")


def write(tmp: pathlib.Path, text: str, name: str = "s.toml") -> pathlib.Path:
    p = tmp / name
    p.write_text(text, encoding="utf-8")
    return p


BASE = """
[sweep]
name = "t"
trials = 2
[axes]
controllers = ["sph-obs"]
scenarios = ["entry"]
"""


@pytest.mark.parametrize(
    ("text", "key", "what"),
    [
        ("colour = 1\n" + BASE, "colour", "unknown key"),
        (BASE + "colour = 1\n", "axes.colour", "unknown key"),
        (BASE.replace('name = "t"', 'name = "t"\ntrails = 3'), "sweep.trails", "unknown key"),
        (BASE.replace("trials = 2", "trials = 0"), "sweep.trials", "integer in 1"),
        (BASE.replace('["entry"]', '"entry"\nscenario = 1'), "axes.scenario", "unknown key"),
        (BASE.replace('["sph-obs"]', "[]"), "axes.controllers", "non-empty list"),
        (BASE + '[design]\nkind = "latin"\n', "design.kind", "grid, one-at-a-time"),
        (BASE + '[design]\nkind = "sobol"\n', "design.samples", "needs `samples`"),
        (BASE + '[[parameter]]\nkey = "h"\nvalues = [1]\n', "parameter[0].key", "dotted key"),
        (BASE + '[[parameter]]\nkey = "gain.h"\nvalues = [1]\n', "parameter[0].key", "must start with"),
        (BASE + '[[parameter]]\nkey = "controller.h"\nvalues = [1]\nstep = 2\n', "parameter[0].step", "unknown key"),
        (BASE + '[[parameter]]\nkey = "controller.h"\nmin = 0.3\nmax = 0.1\nsteps = 2\n', "parameter[0].max", "max >= min"),
        (BASE + '[[parameter]]\nkey = "controller.h"\nmin = 0.1\nmax = 0.3\n', "parameter[0].steps", "needs `steps`"),
        (BASE + '[[parameter]]\nkey = "controller.h"\nvalues = [0.1, "a"]\n', "parameter[0].values", "mixed"),
        (BASE + '[[axes.generated]]\nfamily = "caves"\ncount = 2\n', "axes.generated[0].family", "walls, pockets"),
        ("[sweep\n", "", "not valid TOML"),
    ],
)
def test_the_sweep_file_refuses_bad_keys_naming_file_and_key(
    tmp_path: pathlib.Path, text: str, key: str, what: str
) -> None:
    p = write(tmp_path, text)
    with pytest.raises(SweepError) as e:
        parse(p)
    msg = str(e.value)
    assert str(p) in msg and what in msg, msg
    if key:
        assert f"`{key}`" in msg, msg


@pytest.mark.parametrize(
    ("param", "needle"),
    [
        ('key = "controller.hh"\nvalues = [0.2]', "controller `sph-obs` has no parameter `hh`"),
        ('key = "scenario.physics.frictoin"\nvalues = [0.2]', "frictoin"),
        ('key = "scenario.physics.friction"\nvalues = [-1.0]', "physics.friction"),
        ('key = "profile.latencyy"\nvalues = [0.1]', "latencyy"),
        ('key = "profile.latency"\nvalues = [-0.1]', "profile_overrides.latency"),
        ('key = "controller.detector.zeta"\nvalues = [1.5]', "detector.zeta"),
    ],
)
def test_a_point_the_simulator_would_refuse_stops_the_plan(
    tmp_path: pathlib.Path, param: str, needle: str
) -> None:
    p = write(tmp_path, BASE + "[[parameter]]\n" + param + "\n")
    with pytest.raises(SweepError) as e:
        make_plan(parse(p), tmp_path / "out")
    assert str(p) in str(e.value) and needle in str(e.value), str(e.value)


def test_run_trials_overrides_name_the_key() -> None:
    with pytest.raises(sph_swarm.ScenarioError, match="physics.frictoin"):
        sph_swarm.run_trials("entry", "sph-obs", trials=0, scenario_overrides={"physics": {"frictoin": 1}})
    with pytest.raises(sph_swarm.ParameterError, match="profile_overrides.position_noise"):
        sph_swarm.run_trials("entry", "sph-obs", trials=0, profile_overrides={"position_noise": -1.0})
    with pytest.raises(sph_swarm.ParameterError, match="profile_overrides"):
        sph_swarm.run_trials("entry", "sph-obs", trials=0, profile_overrides={"latency": float("nan")})
    with pytest.raises(sph_swarm.ParameterError, match=r"profile_overrides.command_loss.*\[0, 1\)"):
        sph_swarm.run_trials("entry", "sph-obs", trials=0, profile_overrides={"command_loss": 1.0})
    # Jitter and loss change a trial, deterministically per seed.
    lossy = {"latency_jitter": 0.05, "command_loss": 0.2}
    j1 = sph_swarm.run_trials("barricade", "sph-obs", trials=1, seed=2, profile="toio", profile_overrides=lossy)
    j2 = sph_swarm.run_trials("barricade", "sph-obs", trials=1, seed=2, profile="toio", profile_overrides=lossy)
    j0 = sph_swarm.run_trials("barricade", "sph-obs", trials=1, seed=2, profile="toio")
    assert j1.to_dict()["records"] == j2.to_dict()["records"]
    assert j1.to_dict()["records"] != j0.to_dict()["records"]
    with pytest.raises(sph_swarm.ParameterError, match="expected a dict"):
        sph_swarm.run_trials("entry", "sph-obs", trials=0, profile_overrides=[1])  # type: ignore[arg-type]
    # The scenario survives the round trip through its serialised form, every obstacle type.
    for name in sph_swarm.scenario_names():
        same = sph_swarm.run_trials(name, "sph-obs", trials=0, scenario_overrides={}).scenario
        assert same.to_dict() == sph_swarm.load_scenario(name).to_dict(), name
    moved = sph_swarm.run_trials("entry", "sph-obs", trials=0, scenario_overrides={"physics": {"friction": 0.9}})
    assert moved.scenario.to_dict()["physics"]["friction"] == pytest.approx(0.9)
    # An override changes the trial; an empty one does not.
    a = sph_swarm.run_trials("entry", "sph-obs", trials=1, seed=3).to_dict()
    b = sph_swarm.run_trials("entry", "sph-obs", trials=1, seed=3, scenario_overrides={}).to_dict()
    c = sph_swarm.run_trials(
        "entry", "sph-obs", trials=1, seed=3, scenario_overrides={"controllers": {"sph-obs": {"k_p": 1.5}}}
    ).to_dict()
    assert a == b
    assert a != c


def sweep_cmd(sweep: pathlib.Path, out: pathlib.Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "sph_swarm.sweep", str(sweep), "--out", str(out), "--no-progress", *extra]


def run_sweep(sweep: pathlib.Path, out: pathlib.Path, *extra: str, env: dict[str, str] = ENV) -> dict[str, Any]:
    stats = out.parent / f"{out.name}-stats.json"
    r = subprocess.run(
        sweep_cmd(sweep, out, "--stats", str(stats), *extra), env=env, capture_output=True, text=True, timeout=900
    )
    assert r.returncode == 0, r.stderr
    return dict(json.loads(stats.read_text()))


def files(out: pathlib.Path) -> dict[str, tuple[int, int]]:
    """Every batch file with its inode and modification time (a rewrite changes them)."""
    return {
        str(p.relative_to(out)): (p.stat().st_ino, p.stat().st_mtime_ns)
        for p in (out / "data").rglob("batch-*.parquet")
    }


def select(t: Any, **equal: Any) -> list[dict[str, Any]]:
    """The rows of table `t` whose columns equal the given values, in seed order."""
    rows = [r for r in t.to_pylist() if all(r[k] == v for k, v in equal.items())]
    return sorted(rows, key=lambda r: r["seed"])


LOCAL = """
[sweep]
name = "local"
trials = 25
task_seconds = 0.5
[axes]
controllers = ["sph-obs", "bound"]
scenarios = ["entry", "barricade"]
[[parameter]]
key = "profile.position_noise"
values = [0.0, 0.001]
"""


def test_a_local_ray_sweep_writes_every_trial_once_and_resumes(tmp_path: pathlib.Path) -> None:
    sweep = write(tmp_path, LOCAL)
    out = tmp_path / "out"
    # A partial run (three batches), then the rest: the first three files are not rewritten.
    first = run_sweep(sweep, out, "--workers", "2", "--max-batches", "3")
    assert first["batches_run"] == 3
    kept = files(out)
    assert len(kept) == 3
    rest = run_sweep(sweep, out, "--workers", "2")
    assert rest["batches_skipped"] == 3 and rest["batches_run"] >= 1
    now = files(out)
    assert {k: now[k] for k in kept} == kept
    plan = json.loads((out / "plan.json").read_text())
    assert len(now) == len(plan["batches"])
    t = read(out)
    assert t.num_rows == 2 * 2 * 2 * 25 == 200
    keys = set(zip(t["point"].to_pylist(), t["seed"].to_pylist()))
    assert len(keys) == 200
    # Partitioned by scenario / controller / profile.
    assert sorted({p.parts[-4:-1] for p in (out / "data").rglob("*.parquet")}) == [
        ("scenario=barricade", "controller=bound", "profile=ideal"),
        ("scenario=barricade", "controller=sph-obs", "profile=ideal"),
        ("scenario=entry", "controller=bound", "profile=ideal"),
        ("scenario=entry", "controller=sph-obs", "profile=ideal"),
    ]
    # A third run has nothing to do.
    again = run_sweep(sweep, out, "--workers", "2")
    assert again["batches_run"] == 0 and files(out) == now
    # The records are run_trials' own, point by point (here: a noisy sph-obs point on entry).
    rows = select(t, scenario="entry", controller="sph-obs", **{"profile.position_noise": 0.001})
    direct = sph_swarm.run_trials("entry", "sph-obs", trials=25, seed=0, profile_overrides={"position_noise": 0.001})
    assert [json.loads(r["record"]) for r in rows] == [r.to_dict() for r in direct.records]
    # The noise axis reaches the trials: the noisy records differ from the exact ones.
    exact = sph_swarm.run_trials("entry", "sph-obs", trials=1, seed=0).records[0].to_dict()
    assert exact != json.loads(rows[0]["record"])


def test_an_interrupted_sweep_keeps_its_finished_batches(tmp_path: pathlib.Path) -> None:
    sweep = write(tmp_path, LOCAL.replace('name = "local"', 'name = "interrupted"'))
    out = tmp_path / "out"
    proc = subprocess.Popen(sweep_cmd(sweep, out, "--workers", "2"), env=ENV, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 300
        while not files(out) if (out / "data").exists() else True:
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline
            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    kept = files(out)
    plan = json.loads((out / "plan.json").read_text())
    assert 0 < len(kept) <= len(plan["batches"])
    if len(kept) < len(plan["batches"]):
        assert proc.returncode == 130, err
        assert "rerun the same command to resume" in err
    assert not list((out / "data").rglob(".*.tmp"))
    rest = run_sweep(sweep, out, "--workers", "2")
    assert rest["batches_skipped"] == len(kept)
    now = files(out)
    assert {k: now[k] for k in kept} == kept
    assert read(out).num_rows == 200


def cli() -> str:
    exe = os.environ.get("SPH_SWARM_CLI")
    if not exe:
        pytest.skip("set SPH_SWARM_CLI to a freshly built sph-swarm binary (scripts/test.sh does)")
    assert os.path.exists(exe), f"SPH_SWARM_CLI={exe} does not exist"
    return exe


EQUAL = """
[sweep]
name = "equal"
trials = 3
seed = 5
[axes]
controllers = ["sph-obs"]
scenarios = ["dense_pillar"]
[[parameter]]
key = "controller.h"
values = [0.2]
[[parameter]]
key = "scenario.physics.friction"
values = [0.3]
[[parameter]]
key = "profile.latency"
values = [0.1]
"""


def test_the_sweep_gives_the_command_lines_records(tmp_path: pathlib.Path) -> None:
    # The same (scenario, controller, parameters, seeds) through `sph-swarm run`: the gain in
    # the scenario file's [controllers.sph-obs] table, friction and latency as flags.
    root = pathlib.Path(__file__).resolve().parents[3]
    field = tmp_path / "dense_pillar_h.toml"
    field.write_text((root / "scenarios" / "dense_pillar.toml").read_text() + "\n[controllers.sph-obs]\nh = 0.2\n")
    out_json = tmp_path / "cli.json"
    cmd = [cli(), "run", "--scenario", str(field), "--controller", "sph-obs", "--trials", "3", "--seed", "5"]
    cmd += ["--profile", "ideal", "--friction", "0.3", "--latency", "0.1", "--json", str(out_json)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=600)
    want = json.loads(out_json.read_text())["rows"][0]["records"]
    sweep = write(tmp_path, EQUAL)
    out = tmp_path / "out"
    run_sweep(sweep, out, "--workers", "1")
    got = [json.loads(r) for r in read(out).sort_by("seed")["record"].to_pylist()]
    assert got == want
    assert [r["seed"] for r in got] == [5, 6, 7]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_two_node_ray_cluster_on_localhost_runs_the_sweep(tmp_path: pathlib.Path) -> None:
    ray_cli = str(pathlib.Path(sys.executable).parent / "ray")
    port = free_port()
    address = f"127.0.0.1:{port}"
    # Ray's token authentication, with a token of this test's own for every process.
    token = tmp_path / "token"
    token.write_text(secrets.token_hex(32))
    env = dict(ENV, RAY_AUTH_MODE="token", RAY_AUTH_TOKEN_PATH=str(token))
    common = ["--num-cpus", "1", "--block", "--disable-usage-stats", "--node-ip-address", "127.0.0.1"]
    log = open(tmp_path / "ray-start.log", "w")
    quiet: dict[str, Any] = dict(env=env, start_new_session=True, stdout=log, stderr=subprocess.STDOUT)
    # Ray's session folder holds Unix sockets, whose paths must stay under 108 bytes.
    ray_tmp = tempfile.mkdtemp(prefix="ray-")
    nodes = [
        subprocess.Popen(
            [ray_cli, "start", "--head", "--port", str(port), "--include-dashboard", "false"]
            + ["--temp-dir", ray_tmp] + common,
            **quiet,
        )
    ]  # fmt: skip
    try:
        deadline = time.monotonic() + 180
        check = [ray_cli, "health-check", "--address", address]
        while subprocess.run(check, env=env, capture_output=True).returncode != 0:
            assert nodes[0].poll() is None, (tmp_path / "ray-start.log").read_text()
            assert time.monotonic() < deadline, "the head node did not come up in 180 s"
            time.sleep(1)
        nodes.append(subprocess.Popen([ray_cli, "start", "--address", address] + common, **quiet))
        probe = "import ray,sys,time\nray.init(address=sys.argv[1])\n"
        probe += "t=time.time()\nwhile len([n for n in ray.nodes() if n['Alive']])<2:\n"
        probe += "    assert time.time()-t<180\n    time.sleep(0.5)\n"
        subprocess.run([sys.executable, "-c", probe, address], env=env, check=True, timeout=240, capture_output=True)
        sweep = write(tmp_path, LOCAL.replace('name = "local"', 'name = "cluster"'))
        out = tmp_path / "out"
        stats = run_sweep(sweep, out, "--address", address, env=env)
        assert len(stats["nodes"]) == 2, stats  # both nodes ran batches
        t = read(out)
        assert t.num_rows == 200
        assert len(set(t["node"].to_pylist())) == 2
        # The same records as one process computes them.
        one = select(t, scenario="barricade", controller="bound", **{"profile.position_noise": 0.0})
        direct = sph_swarm.run_trials("barricade", "bound", trials=25, seed=0)
        assert [json.loads(r["record"]) for r in one] == [r.to_dict() for r in direct.records]
    finally:
        for p in reversed(nodes):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(nodes):
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=30)
        log.close()
        shutil.rmtree(ray_tmp, ignore_errors=True)
