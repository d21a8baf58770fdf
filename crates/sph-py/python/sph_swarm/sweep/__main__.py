"""`python -m sph_swarm.sweep SWEEP.toml --out DIR [--address auto|HOST:PORT] [--workers N]`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sph_swarm.sweep.runner import run
from sph_swarm.sweep.schema import SweepError, parse


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m sph_swarm.sweep",
        description="Run a sweep file's trials on Ray into a Parquet dataset (docs/sweeps.md).",
    )
    ap.add_argument("sweep", type=Path, help="the sweep file (TOML)")
    ap.add_argument("--out", type=Path, required=True, help="results folder (a rerun resumes it)")
    ap.add_argument(
        "--address",
        help="join this Ray cluster (`auto`, or the head's HOST:PORT); default: start a local Ray instance",
    )
    ap.add_argument("--workers", type=int, help="CPUs of the local instance (default: all); with --address, tasks in flight / 2")
    ap.add_argument("--max-batches", type=int, help="stop after this many new batches (a partial run)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--stats", type=Path, help="write the run's counts and trials/s to this JSON file")
    a = ap.parse_args(argv)
    if a.workers is not None and a.workers < 1:
        ap.error(f"--workers: expected at least 1, got {a.workers}")
    if a.max_batches is not None and a.max_batches < 0:
        ap.error(f"--max-batches: expected 0 or more, got {a.max_batches}")
    if a.out.exists() and not a.out.is_dir():
        ap.error(f"--out {a.out}: is a file, expected a folder")
    try:
        sweep = parse(a.sweep)
        stats = run(sweep, a.out, address=a.address, workers=a.workers, progress=not a.no_progress, max_batches=a.max_batches)
    except SweepError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted: the finished batches are in {a.out}; rerun the same command to resume", file=sys.stderr)
        return 130
    rate = stats["trials_per_s"]
    print(
        f"{stats['trials_run']} trials in {stats['batches_run']} batches"
        + (f", {rate:.1f} trials/s" if rate else "")
        + f" ({stats['batches_skipped']} batches were already finished); results in {a.out / 'data'}",
        file=sys.stderr,
    )
    if a.stats:
        a.stats.write_text(json.dumps(stats, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
