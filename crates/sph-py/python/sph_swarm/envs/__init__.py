"""Reinforcement-learning environments over the simulator (docs/rl.md).

- SwarmNavEnv (Gymnasium, registered as "SwarmNav-v0"): one centralised agent; the action is
  every robot's commanded velocity, (N, 2) m/s; the observation (N, D) stacks what each robot
  has (own measured pose and velocity, commanded − observed velocity gap, neighbours within a
  radius, the goal), never the obstacles.
- SwarmNavParallelEnv (PettingZoo parallel API): the same trial, one agent per robot
  ("robot_0", ...), each with its own row of the observation, its own velocity and reward.

Both need the optional dependencies: pip install './crates/sph-py[rl]'.
"""

import importlib.util


def _require() -> None:
    missing = [m for m in ("gymnasium", "pettingzoo") if importlib.util.find_spec(m) is None]
    if missing:
        raise ImportError(
            f"sph_swarm.envs needs {' and '.join(missing)}: pip install './crates/sph-py[rl]'"
        )


_require()

import gymnasium  # noqa: E402

from sph_swarm.envs.core import RewardSpec, SwarmCore  # noqa: E402
from sph_swarm.envs.parallel import SwarmNavParallelEnv  # noqa: E402
from sph_swarm.envs.single import SwarmNavEnv  # noqa: E402

if "SwarmNav-v0" not in gymnasium.registry:
    gymnasium.register(id="SwarmNav-v0", entry_point="sph_swarm.envs.single:SwarmNavEnv")

__all__ = ["RewardSpec", "SwarmCore", "SwarmNavEnv", "SwarmNavParallelEnv"]
