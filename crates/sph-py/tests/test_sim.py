"""The simulator from Python: scenarios, Simulation, run_trials, and parity with the CLI."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import sph_swarm

GOOD_TOML = """
name = "open_field"
field = { width = 0.9, height = 0.9 }
start = { min = [0.05, 0.35], max = [0.25, 0.55] }
goal = { point = [0.75, 0.45] }
time_limit = 30.0
"""


def test_builtin_scenarios() -> None:
    names = sph_swarm.scenario_names()
    assert {"entry", "dense_pillar", "barricade", "pocket_maze"} <= set(names)
    for name in names:
        s = sph_swarm.load_scenario(name)
        assert s.name == name and s.source == name
        assert s.n_robots > 0 and s.time_limit > 0
        d = s.to_dict()
        assert d["goal"]["point"] == pytest.approx(list(s.goal))
        assert d["robots"]["count"] == s.n_robots


def test_scenario_geometry() -> None:
    s = sph_swarm.load_scenario("dense_pillar")
    assert s.field_size == pytest.approx((0.9, 0.9))
    assert s.start_area.shape == (2, 2) and np.all(s.start_area[0] < s.start_area[1])
    assert s.goal.shape == (2,) and s.goal_radius > 0
    assert len(s.obstacles) == len(s.to_dict()["obstacles"])
    for outline in s.obstacles:
        assert outline.ndim == 2 and outline.shape[1] == 2 and outline.shape[0] >= 3
    assert "dense_pillar" in repr(s)


def test_scenario_from_file(tmp_path: pathlib.Path) -> None:
    f = tmp_path / "open.toml"
    f.write_text(GOOD_TOML)
    for arg in (str(f), f):
        s = sph_swarm.load_scenario(arg)
        assert s.name == "open_field" and s.source == str(f)
        assert s.n_robots == 8 and s.time_limit == 30.0 and s.obstacles == []


def test_scenario_errors_name_file_and_key(tmp_path: pathlib.Path) -> None:
    with pytest.raises(sph_swarm.ScenarioError, match="unknown scenario `nope`") as e:
        sph_swarm.load_scenario("nope")
    assert e.value.file == "nope" and e.value.key is None
    assert isinstance(e.value, sph_swarm.SphSwarmError) and not isinstance(e.value, ValueError)

    typo = tmp_path / "typo.toml"
    typo.write_text(GOOD_TOML.replace("point", "pont"))
    with pytest.raises(sph_swarm.ScenarioError) as e:
        sph_swarm.load_scenario(typo)
    assert e.value.file == str(typo)
    assert str(typo) in str(e.value) and "pont" in str(e.value)

    bad = tmp_path / "bad.toml"
    bad.write_text(GOOD_TOML + "\n[[obstacles]]\ntype = 'circle'\ncentre = [0.5, 0.5]\nradius = -0.1\n")
    with pytest.raises(sph_swarm.ScenarioError) as e:
        sph_swarm.load_scenario(bad)
    assert e.value.file == str(bad)
    assert e.value.key is not None and e.value.key.startswith("obstacles[0]")
    assert e.value.key in str(e.value)


def test_simulation_steps_one_control_cycle() -> None:
    sim = sph_swarm.Simulation("dense_pillar", "sph-obs", seed=3)
    assert sim.controller == "sph-obs" and sim.seed == 3 and sim.scenario.name == "dense_pillar"
    n = sim.scenario.n_robots
    start = sim.positions
    assert start.shape == (n, 2) and sim.headings.shape == (n,)
    assert sim.time == 0.0 and not sim.done and not sim.success and sim.valid
    lo, hi = sim.scenario.start_area
    assert np.all(start >= lo) and np.all(start <= hi)  # placed in the start area
    assert sim.step() is False
    assert sim.time == pytest.approx(0.1)
    moved = np.linalg.norm(sim.positions - start, axis=1)
    assert np.all(moved > 0) and np.all(moved <= 0.2 * 0.1 + 1e-3)  # at most V_max * period
    assert sim.trajectory.shape == (2, n, 2)
    np.testing.assert_array_equal(sim.trajectory[0], start)
    assert sim.collision_points.shape[1] == 2


def test_simulation_reaches_the_goal_and_infers_obstacles() -> None:
    sim = sph_swarm.Simulation("dense_pillar", "sph-obs", seed=3)
    steps = 0
    while not sim.step():
        steps += 1
    assert sim.done and sim.success and sim.valid
    rec = sim.record()
    assert rec.success and rec.time_to_goal == pytest.approx(sim.time)
    goal = sim.scenario.goal
    assert np.all(np.linalg.norm(sim.positions - goal, axis=1) <= sim.scenario.goal_radius)
    assert rec.trajectory is not None and rec.trajectory.shape == (steps + 2, sim.scenario.n_robots, 2)
    assert rec.collision_points.shape[0] == sim.collision_points.shape[0] >= 1  # pillars were hit
    # Stepping a finished trial does nothing.
    t = sim.time
    assert sim.step() is True and sim.time == t


@pytest.mark.parametrize(
    ("scenario", "controller", "profile"),
    [
        ("dense_pillar", "sph-obs", "ideal"),
        # toio: latency, noise, quantisation and the latency compensator, the same in both.
        ("dense_pillar", "sph-obs", "toio"),
        ("barricade", "bound", "toio"),
    ],
)
def test_simulation_matches_run_trials_record(scenario: str, controller: str, profile: str) -> None:
    trials = sph_swarm.run_trials(scenario, controller, trials=2, seed=10, profile=profile)
    for k, rec in enumerate(trials.records):
        sim = sph_swarm.Simulation(scenario, controller, seed=10 + k, profile=profile)
        mine = sim.run().to_dict()
        assert mine.pop("trajectory") is not None
        assert mine == rec.to_dict()


def test_bound_gets_contacts_in_the_simulator() -> None:
    trials = sph_swarm.run_trials("barricade", "bound", trials=2, seed=0, record_trajectory=True)
    assert all(r.true_contacts > 0 for r in trials.records)
    assert all(r.trajectory is not None for r in trials.records)


def test_run_trials_summary_and_records() -> None:
    t = sph_swarm.run_trials(sph_swarm.load_scenario("dense_pillar"), "sph-obs", trials=4, seed=0)
    assert t.trials == len(t) == 4 and t.controller == "sph-obs" and t.profile == "ideal"
    assert [r.seed for r in t.records] == [0, 1, 2, 3]
    assert t.successes == sum(r.success for r in t.records)
    assert t.reachability == pytest.approx(t.successes / 4)
    times = [r.time_to_goal for r in t.records if r.success]
    if times:
        assert t.mean_time == pytest.approx(np.mean(times))
    else:
        assert t.mean_time is None
    assert t.valid_trials == 4
    assert t[-1].seed == 3 and t[0].to_dict() == t.records[0].to_dict()
    with pytest.raises(IndexError):
        t[4]
    r = t.records[0]
    n = t.scenario.n_robots
    assert r.path_lengths.shape == (n,) and r.final_positions.shape == (n, 2)
    assert r.mean_path_length == pytest.approx(r.path_lengths.mean())
    assert r.trajectory is None and r.min_inter_robot_distance > 0
    assert "dense_pillar" in repr(t)
    # End-state fields and the suite's failure cause, as in the record's dict.
    d = r.to_dict()
    assert r.robots_in_goal_final == d["robots_in_goal_final"] and 0 <= r.robots_in_goal_final <= n
    assert r.max_centroid_departure == d["max_centroid_departure_m"] > 0
    assert r.max_goal_excess_final == d["max_goal_excess_final_m"]
    assert r.first_all_in_goal == d["first_all_in_goal_s"]
    assert r.final_max_speed == d["final_max_speed_mps"] >= 0
    assert r.centroid_drift_final == d["centroid_drift_final_m"] >= 0
    causes = {"never_left_start", "split_swarm", "oscillating_at_goal", "timeout_in_pocket", "timeout_elsewhere", "invalid"}
    for rec in t.records:
        assert (rec.failure_cause is None) == rec.success
        assert rec.failure_cause is None or rec.failure_cause in causes
        if rec.success:
            assert rec.robots_in_goal_final == n and rec.first_all_in_goal is not None


def test_run_trials_is_deterministic_and_thread_independent() -> None:
    a = sph_swarm.run_trials("entry", "sph-obs", trials=3, seed=5, threads=1).to_dict()
    b = sph_swarm.run_trials("entry", "sph-obs", trials=3, seed=5, threads=2).to_dict()
    assert a == b
    c = sph_swarm.run_trials("entry", "sph-obs", trials=3, seed=6).to_dict()
    assert c["records"][0] == a["records"][1]  # trial k uses seed + k


def test_overdrive_is_a_profile_switch_for_sph_obs_only() -> None:
    # docs/extensions.md §10: under `toio` sph-obs's wheel targets are overdriven against the
    # motor lag; `overdrive = False` sends them as they are. No baseline is ever overdriven.
    def rec(controller: str, **over: object) -> list:
        t = sph_swarm.run_trials("barricade", controller, trials=2, seed=0, profile="toio", profile_overrides=over)
        return [r.to_dict() for r in t.records]

    assert rec("sph-obs") != rec("sph-obs", overdrive=False)
    assert rec("bound") == rec("bound", overdrive=False)
    with pytest.raises(sph_swarm.ParameterError, match="profile_overrides.overdrive"):
        rec("sph-obs", overdrive=3)


def test_controller_objects_and_profiles() -> None:
    s = sph_swarm.load_scenario("dense_pillar")
    ctrl = sph_swarm.SphController(s.n_robots, s.goal, obstacle_detection=False)
    plain = sph_swarm.run_trials(s, ctrl, trials=2, seed=0)
    assert plain.controller == "sph"
    assert all(r.collision_points.shape == (0, 2) for r in plain.records)
    toio = sph_swarm.run_trials(s, "sph-obs", trials=2, seed=0, profile="toio")
    assert toio.profile == "toio"
    assert toio.to_dict()["records"] != sph_swarm.run_trials(s, "sph-obs", trials=2, seed=0).to_dict()["records"]


def test_simulation_and_run_trials_errors() -> None:
    with pytest.raises(sph_swarm.ParameterError, match="profile"):
        sph_swarm.run_trials("entry", "sph-obs", trials=1, profile="real")
    with pytest.raises(sph_swarm.ParameterError, match="sph-obs, sph-obs-paper"):
        sph_swarm.Simulation("entry", "orca")
    with pytest.raises(sph_swarm.ParameterError, match="drives 3 robots"):
        sph_swarm.Simulation("entry", sph_swarm.SphController(3, (0.5, 0.5)))
    with pytest.raises(sph_swarm.ScenarioError):
        sph_swarm.run_trials("nope", "sph-obs", trials=1)
    with pytest.raises(TypeError):
        sph_swarm.run_trials("entry", 3, trials=1)
    for bad in (-1, 2.0):
        with pytest.raises(sph_swarm.ParameterError, match="trials"):
            sph_swarm.run_trials("entry", "sph-obs", trials=bad)
        with pytest.raises(sph_swarm.ParameterError, match="seed"):
            sph_swarm.Simulation("entry", "sph-obs", seed=bad)
    with pytest.raises(sph_swarm.ParameterError, match="threads"):
        sph_swarm.run_trials("entry", "sph-obs", trials=1, threads=0)
    assert len(sph_swarm.run_trials("entry", "sph-obs", trials=0)) == 0


def _cli() -> list[str]:
    """The sph-swarm command line, from $SPH_SWARM_CLI (scripts/test.sh builds it and sets it;
    a stale binary found elsewhere would compare against old code)."""
    exe = os.environ.get("SPH_SWARM_CLI")
    if not exe:
        pytest.skip("set SPH_SWARM_CLI to a freshly built sph-swarm binary (scripts/test.sh does)")
    assert os.path.exists(exe), f"SPH_SWARM_CLI={exe} does not exist"
    return [exe]


@pytest.mark.parametrize(
    ("scenario", "controller", "profile"),
    [
        ("dense_pillar", "sph-obs", "ideal"),
        ("barricade", "bound", "ideal"),
        # Under the compensated toio profile both apply the link rule's detector tolerance.
        ("dense_pillar", "sph-obs", "toio"),
    ],
)
def test_results_are_identical_to_the_cli(
    tmp_path: pathlib.Path, scenario: str, controller: str, profile: str
) -> None:
    out = tmp_path / "run.json"
    cmd = _cli() + [
        "run",
        "--scenario", scenario,
        "--controller", controller,
        "--trials", "3",
        "--seed", "7",
        "--profile", profile,
        "--json", str(out),
    ]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, timeout=600)
    doc = json.loads(out.read_text())
    cli = doc["rows"][0]
    py = sph_swarm.run_trials(scenario, controller, trials=3, seed=7, profile=profile).to_dict()
    assert py == cli
    if controller == "sph-obs":
        detector = doc["config"]["jobs"][0]["params"]["sph"]["detector"]
        want = (0.4, 3.0) if profile == "toio" else (0.3, 2.0)
        assert (detector["zeta"], detector["threshold"]) == pytest.approx(want)
