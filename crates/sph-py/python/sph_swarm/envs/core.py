"""What the two environments share: the commanded trial, observations and rewards.

Reward of robot i for one 0.1 s cycle (docs/rl.md):

    r_i = progress_scale * (d_i(t - dt) - d_i(t)) - contact_penalty * touched_i

d_i is the distance, m, from robot i's true body centre to the goal point; touched_i is 1 when
the robot touched an obstacle or a wall during the cycle (ground truth, which the robot is
never shown). The centralised environment's reward is the sum over robots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np

from sph_swarm._sph_swarm import CommandedSimulation, Scenario, load_scenario


@dataclass(frozen=True)
class RewardSpec:
    """Reward weights: progress in 1/m (10: 0.1 reward per cm of progress), and the penalty
    per robot in contact per cycle."""

    progress_scale: float = 10.0
    contact_penalty: float = 0.1


#: Largest commanded speed the action boxes allow per axis, m/s (toio's wheel limit, 0.32 m/s,
#: rounded down; the drive saturates the wheels at that limit anyway).
V_BOX = 0.3


class SwarmCore:
    """One commanded trial and its observation and reward rules; the environments wrap it.

    scenario: a Scenario or a built-in name / .toml path. profile: "ideal" or "toio".
    radius: neighbour radius, m. neighbours: K, neighbour slots per robot.
    """

    def __init__(
        self,
        scenario: Union[str, Scenario] = "dense_pillar",
        *,
        profile: str = "ideal",
        radius: float = 0.15,
        neighbours: int = 4,
        reward: Optional[RewardSpec] = None,
    ) -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        self.profile = profile
        if not (np.isfinite(radius) and radius >= 0.0):
            raise ValueError(f"radius must be a finite distance >= 0 m, got {radius!r}")
        if int(neighbours) != neighbours or neighbours < 0:
            raise ValueError(f"neighbours must be an integer >= 0, got {neighbours!r}")
        self.radius = float(radius)
        self.neighbours = int(neighbours)
        self.reward = reward or RewardSpec()
        self.n = int(self.scenario.n_robots)
        self.width = 11 + 5 * self.neighbours
        # Every observation value lies within ±obs_bound: positions and offsets within the
        # field, headings in [-π, π], velocities far below 10 m/s (toio: 0.32 m/s).
        w, h = self.scenario.field_size
        self.obs_bound = float(10.0 * max(w, h, 1.0))
        self.sim: Optional[CommandedSimulation] = None
        self._dist = np.zeros(self.n)

    def start(self, seed: int) -> np.ndarray:
        """A new trial with the robots placed from `seed` (as trial `seed` of run_trials);
        returns the observation."""
        self.sim = CommandedSimulation(self.scenario, seed=seed, profile=self.profile)
        self._dist = self._distances()
        return self.observe()

    def _distances(self) -> np.ndarray:
        assert self.sim is not None
        return self.sim.goal_distances

    def observe(self) -> np.ndarray:
        assert self.sim is not None
        return self.sim.observe(self.radius, self.neighbours)

    def step(self, velocities: Any) -> tuple[np.ndarray, np.ndarray, bool, bool, dict[str, Any]]:
        """One cycle: (observation, per-robot rewards, terminated, truncated, info)."""
        if self.sim is None:
            raise RuntimeError("step() before reset()")
        # Shape and finiteness are checked by the simulator (errors name `velocities`).
        sim = self.sim
        done = sim.step(velocities)
        d = sim.goal_distances
        touched = sim.in_contact
        r = self.reward.progress_scale * (self._dist - d) - self.reward.contact_penalty * touched
        self._dist = d
        outcome = sim.outcome if done else "running"
        info = {"time": sim.time, "outcome": outcome, "contacts": int(np.count_nonzero(touched))}
        if outcome == "invalid":
            info["invalid_reason"] = sim.invalid_reason
        obs = sim.observe(self.radius, self.neighbours)
        return obs, r, outcome in ("success", "invalid"), outcome == "time_limit", info
