"""Environment steps per second of SwarmNav-v0 on one core (docs/rl.md).

    taskset -c 0 python crates/sph-py/bench/env_steps.py dense_pillar 5000 5

Runs `repeats` blocks of `steps` environment steps (8 robots on the built-in fields) with
random actions from the action space, resetting whenever an episode ends, and prints each
block's rate and the median. The timed region is env.step alone (the action draw excluded).
"""

import statistics
import sys
import time

import numpy as np

import sph_swarm.envs  # noqa: F401  (registers SwarmNav-v0)
import gymnasium


def main() -> None:
    scenario = sys.argv[1] if len(sys.argv) > 1 else "dense_pillar"
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    env = gymnasium.make("SwarmNav-v0", scenario=scenario).unwrapped
    env.reset(seed=0)
    env.action_space.seed(0)
    rates = []
    for _ in range(repeats):
        spent = 0.0
        for _ in range(steps):
            a = env.action_space.sample()
            t0 = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(a)
            spent += time.perf_counter() - t0
            if terminated or truncated:
                env.reset()
        rates.append(steps / spent)
        print(f"{steps} steps: {steps / spent:.0f} steps/s")
    print(f"{scenario}, {env.core.n} robots: median {statistics.median(rates):.0f} env steps/s")


if __name__ == "__main__":
    main()
