"""sph_swarm.envs (docs/rl.md): the Gymnasium and PettingZoo environments over CommandedSimulation.

Skipped when gymnasium / pettingzoo are not installed (the `rl` extra; scripts/test.sh installs
them from requirements-test.txt).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import sph_swarm

gymnasium = pytest.importorskip("gymnasium", reason="the rl extra (gymnasium) is not installed")
envs = pytest.importorskip("sph_swarm.envs")

ROOT = Path(__file__).resolve().parents[3]


def load_example():
    spec = importlib.util.spec_from_file_location("rl_sph_policy", ROOT / "examples" / "rl_sph_policy.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_gymnasium_env_checker_passes() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("SwarmNav-v0", scenario="barricade")
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (8, 11 + 5 * 4)
    assert env.action_space.shape == (8, 2)


def test_pettingzoo_parallel_api_test_passes() -> None:
    pytest.importorskip("pettingzoo", reason="the rl extra (pettingzoo) is not installed")
    from pettingzoo.test import parallel_api_test

    env = envs.SwarmNavParallelEnv("entry")
    parallel_api_test(env, num_cycles=50)
    assert env.possible_agents == [f"robot_{i}" for i in range(8)]


def test_sph_policy_in_the_env_equals_run_trials() -> None:
    example = load_example()
    ref = sph_swarm.run_trials("dense_pillar", "sph-obs", trials=2, seed=0).records
    for k in range(2):
        rec, ctrl = example.sph_policy_episode("dense_pillar", k)
        assert example.same_result(rec, ctrl, ref[k])
        assert rec.time_to_goal == ref[k].time_to_goal and rec.path_lengths.tolist() == ref[k].path_lengths.tolist()
    assert ref[0].success and len(ref[0].collision_points) > 0  # a non-trivial comparison


def test_observation_is_what_robots_have_and_reward_follows_its_rule() -> None:
    env = gymnasium.make("SwarmNav-v0", scenario="dense_pillar", radius=0.2, neighbours=3).unwrapped
    obs, info = env.reset(seed=5)
    sim = env.sim
    assert info["trial_seed"] == 5
    np.testing.assert_allclose(obs[:, 0:2], sim.observed_positions, atol=1e-6)
    np.testing.assert_allclose(obs[:, 2], sim.observed_headings, atol=1e-6)
    goal = np.asarray(sim.goal)
    np.testing.assert_allclose(obs[:, 9:11], goal - obs[:, 0:2], atol=1e-6)
    # Neighbours: within the radius, nearest first, flagged.
    p = obs[:, 0:2]
    for i in range(8):
        d = np.linalg.norm(p - p[i], axis=1)
        d[i] = np.inf
        inside = np.sort(d[d <= 0.2])[:3]
        flags = obs[i, 11 + 4 :: 5]
        assert flags.sum() == len(inside)
        got = [np.hypot(*obs[i, 11 + 5 * k : 13 + 5 * k]) for k in range(len(inside))]
        np.testing.assert_allclose(got, inside, atol=1e-5)
    # Same observation for the same seed, whatever happened before (Gymnasium's seeding).
    before = obs.copy()
    env.step(np.full((8, 2), 0.1, dtype=np.float32))
    again, _ = env.reset(seed=5)
    np.testing.assert_array_equal(again, before)
    # Driving straight at the goal: positive progress reward; the gap is commanded - observed.
    sim = env.sim
    d0 = np.linalg.norm(sim.positions - goal, axis=1)
    toward = (goal - again[:, 0:2]) / np.linalg.norm(goal - again[:, 0:2], axis=1, keepdims=True) * 0.1
    obs1, r, terminated, truncated, info = env.step(toward.astype(np.float32))
    d1 = np.linalg.norm(sim.positions - goal, axis=1)
    spec = env.core.reward
    expected = spec.progress_scale * (d0 - d1).sum() - spec.contact_penalty * info["contacts"]
    assert r == pytest.approx(expected, abs=1e-4)  # distances in f32 in the simulator
    assert r > 0 and not terminated and not truncated


def test_contact_penalty_counts_robots_that_touch() -> None:
    env = gymnasium.make("SwarmNav-v0", scenario="barricade").unwrapped
    env.reset(seed=0)
    # Everyone drives left into the wall behind the start area for 3 s.
    contacts = 0
    for _ in range(30):
        _, r, _, _, info = env.step(np.tile(np.float32([-0.2, 0.0]), (8, 1)))
        contacts += info["contacts"]
    assert contacts > 0, "the left wall is reached"
    assert info["contacts"] == int(env.sim.in_contact.sum())


def test_bad_actions_and_arguments_are_named() -> None:
    env = gymnasium.make("SwarmNav-v0", scenario="entry").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="velocities"):
        env.step(np.full((8, 2), np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="velocities"):
        env.step(np.zeros((3, 2), dtype=np.float32))
    par = envs.SwarmNavParallelEnv("entry")
    par.reset(seed=0)
    with pytest.raises(ValueError, match="robot_2"):
        par.step({"robot_2": np.zeros(3)})
    with pytest.raises(ValueError, match="radius"):
        envs.SwarmNavEnv("entry", radius=-1.0)
    with pytest.raises(sph_swarm.ScenarioError):
        envs.SwarmNavEnv("no_such_field")


def test_time_limit_truncates() -> None:
    env = envs.SwarmNavEnv("entry")
    env.reset(seed=1)
    zero = np.zeros((8, 2), dtype=np.float32)
    steps, truncated, terminated = 0, False, False
    while not (truncated or terminated):
        _, _, terminated, truncated, info = env.step(zero)
        steps += 1
    assert truncated and not terminated and info["outcome"] == "time_limit"
    assert steps == round(env.sim.time_limit / env.sim.period)
