"""Running a plan on Ray: one task per batch, results written by the driver as they come
back, finished batches skipped on a rerun, a progress bar with trials/s and the ETA."""

from __future__ import annotations

import logging
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Optional

from .plan import Batch, Plan, Source, Point, make_plan, run_point, sweep_hash
from .results import finished, rows, write_batch
from .schema import Sweep, SweepError


def _task(sources: list[Source], points: list[Point], batch: Batch) -> tuple[int, list[Any], str, float]:
    """One batch on a worker: run_trials per segment (one thread: Ray gives the task one
    CPU); the records come back to the driver as dicts, so workers share no filesystem."""
    import ray

    t0 = time.perf_counter()
    scratch = Path(tempfile.gettempdir()) / f"sph-sweep-{os.getuid()}"
    out = []
    for point_index, first_seed, count in batch.segments:
        p = points[point_index]
        trials = run_point(sources[p.source], p, first_seed, count, scratch)
        records = [t.to_dict() for t in trials.records]
        causes = [t.failure_cause for t in trials.records]
        out.append((point_index, records, causes))
    node = ray.get_runtime_context().get_node_id()
    return batch.index, out, node, time.perf_counter() - t0


def load_or_make_plan(sweep: Sweep, out: Path, log: Callable[[str], None]) -> Plan:
    """OUT/plan.json when it was made by this sweep file; else a new plan, written atomically."""
    path = out / "plan.json"
    if path.exists():
        plan = Plan.from_json(path.read_text(encoding="utf-8"), path)
        if plan.sweep_hash != sweep_hash(sweep):
            raise SweepError(
                f"{out}: holds the results of another sweep file (plan.json's sweep_hash differs from "
                f"{sweep.path}'s); use a new --out, or the sweep file it was made with"
            )
        return plan
    out.mkdir(parents=True, exist_ok=True)
    plan = make_plan(sweep, out, log)
    tmp = path.with_name(f".plan.json.{os.getpid()}.tmp")
    tmp.write_text(plan.to_json(), encoding="utf-8")
    os.replace(tmp, path)
    return plan


def run(
    sweep: Sweep,
    out: Path,
    address: Optional[str] = None,
    workers: Optional[int] = None,
    progress: bool = True,
    max_batches: Optional[int] = None,
    log: Callable[[str], None] = lambda m: print(m, file=sys.stderr),
) -> dict[str, Any]:
    """Run (or resume) `sweep` into `out`. With no address a local Ray instance with
    `workers` CPUs (default: all) is started; with one (`auto`, `HOST:PORT`) the sweep joins
    that cluster. `max_batches` stops after that many new batches (a partial run).
    Returns counts and the measured trials per second."""
    import ray
    from ray.exceptions import RayError
    from tqdm import tqdm  # type: ignore[import-untyped]

    plan = load_or_make_plan(sweep, out, log)
    done = finished(out, plan)
    todo = [b for b in plan.batches if b.index not in done]
    if max_batches is not None:
        todo = todo[:max_batches]
    total = plan.total_trials
    done_trials = sum(b.trials for b in plan.batches if b.index in done)
    log(
        f"sweep {plan.sweep_name}: {len(plan.points)} points, {total} trials in {len(plan.batches)} "
        f"batches ({', '.join(f'{c}: {n} trials/task' for c, n in plan.batch_trials.items())}); "
        f"{len(done)} batches already finished"
    )
    stats: dict[str, Any] = {
        "batches_run": 0,
        "trials_run": 0,
        "batches_skipped": len(done),
        "seconds": 0.0,
        "trials_per_s": None,
        "nodes": [],
    }
    if not todo:
        return stats
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False)
        else:
            ray.init(
                num_cpus=workers or os.cpu_count(),
                include_dashboard=False,
                logging_level=logging.WARNING,
                log_to_driver=False,
                object_store_memory=100 * 1024 * 1024,
            )
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        slots = workers if (workers and address) else cpus
        remote = ray.remote(num_cpus=1, max_retries=2)(_task)
        sources_ref = ray.put(plan.sources)
        points_ref = ray.put(plan.points)
        pending: dict[Any, Batch] = {}
        queue = list(todo)
        nodes: set[str] = set()
        t0 = time.perf_counter()
        bar = tqdm(total=total, initial=done_trials, unit="trial", disable=not progress, mininterval=1.0, smoothing=0.1)
        try:
            while queue or pending:
                # Keep two tasks per CPU in flight: enough to hide the driver's writes.
                while queue and len(pending) < 2 * slots:
                    b = queue.pop(0)
                    pending[remote.remote(sources_ref, points_ref, b)] = b
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    batch = pending.pop(ref)
                    try:
                        index, results, node, _secs = ray.get(ref)
                    except RayError as e:
                        part = plan.partition(batch)
                        raise SweepError(
                            f"batch {batch.index} ({part['scenario']} / {part['controller']} / {part['profile']}) "
                            f"failed on a worker; the finished batches are kept: {e}"
                        ) from None
                    assert index == batch.index
                    write_batch(out, plan, batch, rows(plan, batch, results, node))
                    nodes.add(node)
                    stats["batches_run"] += 1
                    stats["trials_run"] += batch.trials
                    bar.update(batch.trials)
        finally:
            bar.close()
            # A local instance is shut down below, which ends its tasks. Force-cancelling them
            # first races replies already on their way and can abort the driver inside Ray
            # (then an interrupted sweep would exit 1, not 130); so only tasks left in a
            # session the caller owns are cancelled, and gently.
            if not started_here:
                for ref in pending:
                    ray.cancel(ref)
        secs = time.perf_counter() - t0
        stats["seconds"] = secs
        stats["trials_per_s"] = stats["trials_run"] / secs if secs > 0 else None
        stats["nodes"] = sorted(nodes)
        return stats
    finally:
        if started_here:
            ray.shutdown()
