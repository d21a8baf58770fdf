"""The PettingZoo parallel environment: one agent per robot over the same trial."""

from __future__ import annotations

from typing import Any, Optional, Union

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv  # type: ignore[import-untyped]

from sph_swarm._sph_swarm import Scenario
from sph_swarm.envs.core import V_BOX, RewardSpec, SwarmCore


class SwarmNavParallelEnv(ParallelEnv):
    """Every robot an agent ("robot_0", ..., "robot_{N-1}"), acting simultaneously.

    Agent i observes row i of SwarmNavEnv's observation, (D,) float32, acts with its own
    commanded velocity, (2,) m/s, and gets its own reward (sph_swarm.envs.core). All agents
    end together: terminations on success or an invalid trial, truncations at the time limit.
    An action missing from the dict is a zero velocity. reset(seed=k) places the robots as
    trial k of run_trials; reset() without a seed draws one from the environment's generator.
    """

    metadata = {"render_modes": [], "name": "sph_swarm_nav_v0"}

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
        self.possible_agents = [f"robot_{i}" for i in range(self.core.n)]
        self.agents: list[str] = []
        self._rng = np.random.default_rng()
        self.render_mode = None
        self._obs_space = spaces.Box(-self.core.obs_bound, self.core.obs_bound, shape=(self.core.width,), dtype=np.float32)
        self._act_space = spaces.Box(-V_BOX, V_BOX, shape=(2,), dtype=np.float32)

    def observation_space(self, agent: str) -> spaces.Box:
        """Agent `agent`'s observation space (the same object on every call)."""
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        """Agent `agent`'s action space (the same object on every call)."""
        return self._act_space

    def reset(
        self, seed: Optional[int] = None, options: Optional[dict[str, Any]] = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            trial_seed = seed
        else:
            trial_seed = int(self._rng.integers(0, 2**63))
        obs = self.core.start(trial_seed)
        self.agents = list(self.possible_agents)
        return (
            {a: obs[i] for i, a in enumerate(self.agents)},
            {a: {"trial_seed": trial_seed} for a in self.agents},
        )

    def step(self, actions: dict[str, Any]) -> tuple[
        dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]
    ]:
        if not self.agents:
            raise RuntimeError("step() after the episode ended: call reset()")
        v = np.zeros((self.core.n, 2))
        for i, a in enumerate(self.possible_agents):
            if a in actions:
                act = np.asarray(actions[a], dtype=np.float64)
                if act.shape not in ((2,), (1, 2)):
                    raise ValueError(f"action of {a}: expected a (2,) velocity in m/s, got shape {act.shape}")
                v[i] = act.reshape(2)
        obs, r, terminated, truncated, info = self.core.step(v)
        agents = self.agents
        out = (
            {a: obs[i] for i, a in enumerate(agents)},
            {a: float(r[i]) for i, a in enumerate(agents)},
            {a: terminated for a in agents},
            {a: truncated for a in agents},
            {a: dict(info) for a in agents},
        )
        if terminated or truncated:
            self.agents = []
        return out

    @property
    def sim(self) -> Any:
        """The CommandedSimulation of the current episode."""
        return self.core.sim
