"""SwarmNav-v0: the Gymnasium environment, one centralised agent for the whole swarm."""

from __future__ import annotations

from typing import Any, Optional, Union

import gymnasium
import numpy as np
from gymnasium import spaces

from sph_swarm._sph_swarm import Scenario
from sph_swarm.envs.core import V_BOX, RewardSpec, SwarmCore


class SwarmNavEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """Navigate a swarm to the goal of a scenario without seeing its obstacles.

    Action: (N, 2) float32, every robot's commanded effective-centre velocity, m/s, within
    ±0.3 m/s per axis (not clipped: the drive saturates the wheels). Observation: (N, D)
    float32, row i what robot i has (SwarmCore.observe, docs/rl.md). Reward: the sum of the
    robots' rewards (sph_swarm.envs.core). terminated: success (all robots in the goal, slow)
    or an invalid trial; truncated: the scenario's time limit.

    Seeding: reset(seed=k) seeds the environment's generator and places the robots as trial
    k of run_trials (seed k); reset() without a seed draws the trial seed from the generator.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario: Union[str, Scenario] = "dense_pillar",
        *,
        profile: str = "ideal",
        radius: float = 0.15,
        neighbours: int = 4,
        reward: Optional[RewardSpec] = None,
    ) -> None:
        self.core = SwarmCore(scenario, profile=profile, radius=radius, neighbours=neighbours, reward=reward)
        n, w = self.core.n, self.core.width
        self.observation_space = spaces.Box(-self.core.obs_bound, self.core.obs_bound, shape=(n, w), dtype=np.float32)
        self.action_space = spaces.Box(-V_BOX, V_BOX, shape=(n, 2), dtype=np.float32)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        trial_seed = seed if seed is not None else int(self.np_random.integers(0, 2**63))
        obs = self.core.start(trial_seed)
        return obs, {"trial_seed": trial_seed, "time": 0.0}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, r, terminated, truncated, info = self.core.step(action)
        return obs, float(r.sum()), terminated, truncated, info

    @property
    def sim(self) -> Any:
        """The CommandedSimulation of the current episode (its record(), poses, time)."""
        return self.core.sim
