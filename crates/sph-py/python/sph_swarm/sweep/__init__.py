"""Sweeps of the simulator's trials on Ray (docs/sweeps.md).

A sweep file (TOML) names the axes: controllers, robot profiles, scenarios (built-in names,
files, folders, generated families), parameters (of the controller, the scenario or the
profile; a grid, one at a time, random, Sobol or Morris design) and the seeds. The trials are
cut into tasks of about `sweep.task_seconds` each, run as Ray tasks through
`sph_swarm.run_trials`, and written to a Parquet dataset partitioned by scenario, controller
and profile; a rerun into the same folder skips the finished batches.

    python -m sph_swarm.sweep SWEEP.toml --out DIR [--address auto|HOST:PORT] [--workers N]

Needs the `sweep` extra: `pip install './crates/sph-py[sweep]'` (ray, pyarrow, scipy, SALib,
tqdm).
"""

from sph_swarm.sweep.plan import Plan, make_plan
from sph_swarm.sweep.results import read
from sph_swarm.sweep.runner import run
from sph_swarm.sweep.schema import Sweep, SweepError, parse

__all__ = ["Plan", "Sweep", "SweepError", "make_plan", "parse", "read", "run"]
