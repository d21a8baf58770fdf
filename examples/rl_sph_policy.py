"""The paper's SPH controller as a policy inside the Gymnasium environment SwarmNav-v0.

    pip install './crates/sph-py[rl]'
    python examples/rl_sph_policy.py                          # dense_pillar, seeds 0..4
    python examples/rl_sph_policy.py --scenario barricade --trials 3

Each episode: reset(seed=k) places the robots as trial k of run_trials; every cycle the
controller reads the robots' measured poses (the environment's observation columns 0-2: x, y,
heading) and its commanded velocities are the action. The records equal run_trials'
(success, time to goal, path lengths, contacts, final poses; the inferred points are the
controller's, since the environment's robots are driven from outside), which the script checks;
an RL policy is compared against the controller on exactly this footing (docs/rl.md).
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import sph_swarm
import sph_swarm.envs  # noqa: F401  (registers SwarmNav-v0)


def sph_policy_episode(scenario: str, seed: int) -> tuple[sph_swarm.Trial, sph_swarm.Controller]:
    """One episode of SwarmNav-v0 driven by the sph-obs controller; returns the episode's
    trial record and the controller (which holds the collision points it inferred: the
    environment's record has none, its robots being driven from outside)."""
    env = gymnasium.make("SwarmNav-v0", scenario=scenario, neighbours=0)
    obs, _ = env.reset(seed=seed)
    core = env.unwrapped.core  # type: ignore[attr-defined]
    ctrl = sph_swarm.make_controller("sph-obs", core.n, core.scenario.goal, seed=seed)
    done = False
    while not done:
        # Measured positions and headings (columns 0-2), the velocity the controller asks for
        # (before the drive's saturation) is the action.
        velocities, _wheels = ctrl.step(obs[:, 0:2], obs[:, 2], requested=True)
        obs, _reward, terminated, truncated, _info = env.step(velocities.astype(np.float32))
        done = terminated or truncated
    rec: sph_swarm.Trial = core.sim.record()
    env.close()
    return rec, ctrl


def same_result(rec: sph_swarm.Trial, ctrl: sph_swarm.Controller, ref: sph_swarm.Trial) -> bool:
    """Whether an episode (record + controller) is the run_trials trial `ref`: every field of
    the record but the collision points, which the controller holds, equal."""
    a, b = rec.to_dict(), ref.to_dict()
    points = b.pop("collision_points"), b.pop("collision_points_detected")
    a.pop("collision_points"), a.pop("collision_points_detected")
    # The same f32 points (the record prints them as the shortest decimals, the controller
    # as float64).
    held = ctrl.collision_points.astype(np.float32)
    ref_points = np.asarray(points[0], dtype=np.float32).reshape(-1, 2)
    return a == b and np.array_equal(held, ref_points) and len(held) == points[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="dense_pillar")
    ap.add_argument("--trials", type=int, default=5)
    args = ap.parse_args()
    ref = sph_swarm.run_trials(args.scenario, "sph-obs", trials=args.trials, seed=0).records
    for k in range(args.trials):
        rec, ctrl = sph_policy_episode(args.scenario, k)
        same = same_result(rec, ctrl, ref[k])
        print(f"seed {k}: env {rec!r}, run_trials {ref[k]!r}, identical records: {same}")
        if not same:
            raise SystemExit(f"seed {k}: the environment's record differs from run_trials'")


if __name__ == "__main__":
    main()
