"""The results dataset: one Parquet file per finished batch under
`OUT/data/scenario=<label>/controller=<name>/profile=<name>/` (hive partitioning), written
atomically; a batch whose file exists is finished."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Optional

from .plan import Batch, Plan

#: The record's scalar fields kept as columns (every field, arrays included, is also in the
#: `record` column as the command line's results file has it).
RECORD_COLUMNS: dict[str, str] = {
    "seed": "int64",
    "success": "bool",
    "valid": "bool",
    "invalid_reason": "str",
    "time_to_goal_s": "float",
    "sim_time_s": "float",
    "mean_path_length_m": "float",
    "collision_points_detected": "int64",
    "true_contacts": "int64",
    "true_wall_contacts": "int64",
    "min_inter_robot_distance_m": "float",
    "robots_in_goal_final": "int64",
    "max_goal_excess_final_m": "float",
    "first_all_in_goal_s": "float",
    "time_to_95_percent_in_goal_s": "float",
}


def _arrow_type(name: str) -> Any:
    import pyarrow as pa  # type: ignore[import-untyped]

    return {
        "int": pa.int64(),
        "int64": pa.int64(),
        "float": pa.float64(),
        "bool": pa.bool_(),
        "str": pa.string(),
    }[name]


def schema(plan: Plan) -> Any:
    """The columns of every batch file (the partition keys live in the path)."""
    import pyarrow as pa  # type: ignore[import-untyped]

    fields = [
        pa.field("sweep", pa.string()),
        pa.field("batch", pa.int64()),
        pa.field("point", pa.int64()),
        pa.field("setting", pa.int64()),
        pa.field("varied", pa.string()),
        pa.field("scenario_source", pa.string()),
    ]
    fields += [pa.field(k, _arrow_type(plan.param_types[k])) for k in plan.param_keys]
    fields += [pa.field(k, _arrow_type(t)) for k, t in RECORD_COLUMNS.items()]
    fields += [pa.field("failure_cause", pa.string()), pa.field("node", pa.string()), pa.field("record", pa.string())]
    return pa.schema(fields)


def batch_path(out: Path, plan: Plan, batch: Batch) -> Path:
    part = plan.partition(batch)
    d = out / "data"
    for k in ("scenario", "controller", "profile"):
        d = d / f"{k}={part[k]}"
    return d / f"batch-{batch.index:06d}.parquet"


def finished(out: Path, plan: Plan) -> set[int]:
    return {b.index for b in plan.batches if batch_path(out, plan, b).exists()}


def rows(plan: Plan, batch: Batch, results: list[tuple[int, list[dict[str, Any]], list[Optional[str]]]], node: str) -> dict[str, list[Any]]:
    """Columns of one batch: per segment the point and its records (dicts as the command
    line writes them) with their failure causes."""
    cols: dict[str, list[Any]] = {f: [] for f in schema(plan).names}
    for point_index, records, causes in results:
        p = plan.points[point_index]
        for rec, cause in zip(records, causes):
            cols["sweep"].append(plan.sweep_name)
            cols["batch"].append(batch.index)
            cols["point"].append(p.index)
            cols["setting"].append(p.setting)
            cols["varied"].append(p.varied)
            cols["scenario_source"].append(plan.sources[p.source].ref)
            for k in plan.param_keys:
                cols[k].append(p.params.get(k))
            for k in RECORD_COLUMNS:
                cols[k].append(rec.get(k))
            cols["failure_cause"].append(cause)
            cols["node"].append(node)
            cols["record"].append(json.dumps(rec, sort_keys=True))
    return cols


def write_batch(out: Path, plan: Plan, batch: Batch, cols: dict[str, list[Any]]) -> Path:
    """Write the batch's file atomically (a hidden temporary file, then a rename), so a
    reader or a resumed sweep never sees half a batch."""
    import pyarrow as pa  # type: ignore[import-untyped]
    import pyarrow.parquet as pq  # type: ignore[import-untyped]

    path = batch_path(out, plan, batch)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pydict(cols, schema=schema(plan))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def read(out: os.PathLike[str] | str) -> Any:
    """The sweep's results as one pyarrow Table (partition columns scenario, controller and
    profile included); hidden temporary files are skipped."""
    import pyarrow as pa  # type: ignore[import-untyped]
    import pyarrow.dataset as ds  # type: ignore[import-untyped]

    data = Path(out) / "data"
    if not data.is_dir():
        raise FileNotFoundError(f"{data}: no sweep results here")
    keys = pa.schema([(k, pa.string()) for k in ("scenario", "controller", "profile")])
    part = ds.partitioning(keys, flavor="hive")
    return ds.dataset(data, format="parquet", partitioning=part).to_table()
