"""Median time of one SphController.step from Python, for comparison with the Rust example.

    python crates/sph-py/bench/swarm_step.py 1000 200
    cargo run --release -p sph-core --example swarm_step -- 1000 200

Same set-up as the Rust example (crates/sph-core/examples/swarm_step.rs): default parameters,
N robots on a square lattice of spacing sqrt(pi (kappa h)^2 / 20) (about 20 neighbours in the
kernel support), jittered by U(-0.06, 0.06) m, random headings, each robot's goal its start;
the robots obey their commands exactly. The timed region is the whole Python call (array
conversion in and out included); the Rust example times the Rust step alone.
"""

import math
import sys
import time

import numpy as np

import sph_swarm


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 200
    params = sph_swarm.default_params("sph-obs")
    spacing = math.sqrt(math.pi * (params["kappa"] * params["h"]) ** 2 / 20.0)
    side = math.ceil(math.sqrt(n))
    rng = np.random.default_rng(1)
    i = np.arange(n)
    pos = np.column_stack([i % side, i // side]).astype(np.float64) * spacing
    pos += rng.uniform(-0.06, 0.06, size=(n, 2))
    headings = rng.uniform(-3.1, 3.1, size=n)
    ctrl = sph_swarm.SphController(n, goal=pos.copy())
    period = ctrl.period
    times = []
    for _ in range(steps):
        t = time.perf_counter()
        v, _ = ctrl.step(pos, headings)
        times.append(time.perf_counter() - t)
        pos += v * period
    med = sorted(times)[len(times) // 2]
    print(f"N = {n}: median step {med * 1e3:.3f} ms ({med * 1e9 / n:.1f} ns per robot)")


if __name__ == "__main__":
    main()
