"""From a sweep file to a plan: the points (one scenario, controller, profile and parameter
setting each), their trials, and the batches (tasks) the trials are cut into.

The plan is written once, to `OUT/plan.json`, and a rerun reuses it, so the batches of a
resumed sweep are the batches of the first run whatever the machine timed (docs/sweeps.md).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Optional, Sequence

from .schema import Parameter, Sweep, SweepError, Value

#: Version of the plan layout in plan.json (a plan of another version is refused).
PLAN_VERSION = 1
#: Points per controller whose pilot trial sizes the batches (docs/sweeps.md, batching rule).
PILOT_POINTS = 8


@dataclass(frozen=True)
class Source:
    """A scenario of the sweep: a built-in name, or a file whose text travels with the task
    (so that a worker on another host needs no copy of it)."""

    label: str
    ref: str  # the built-in name, or the file's path on the driver
    text: Optional[str] = None


@dataclass(frozen=True)
class Point:
    """One setting of every axis; its trials use seeds `seed .. seed + trials`."""

    index: int
    source: int  # index into Plan.sources
    controller: str
    profile: str
    params: dict[str, Value]
    varied: Optional[str]  # one-at-a-time: the parameter this point moves (None: baseline)
    setting: int  # index of the parameter setting in the design (a Morris sample's row)


@dataclass(frozen=True)
class Batch:
    """One task: consecutive trials of consecutive points in one partition
    (scenario, controller, profile). Segments are (point, first seed, count)."""

    index: int
    segments: tuple[tuple[int, int, int], ...]

    @property
    def trials(self) -> int:
        return sum(c for _, _, c in self.segments)


@dataclass
class Plan:
    sweep_name: str
    sweep_hash: str
    seed: int
    trials: int
    sources: list[Source]
    points: list[Point]
    batches: list[Batch]
    param_keys: list[str]
    param_types: dict[str, str]  # key -> "int", "float", "bool" or "str"
    seconds_per_trial: dict[str, float]  # pilot: controller -> s
    batch_trials: dict[str, int]  # controller -> trials per task
    morris_problem: Optional[dict[str, Any]] = None

    @property
    def total_trials(self) -> int:
        return sum(b.trials for b in self.batches)

    def partition(self, batch: Batch) -> dict[str, str]:
        p = self.points[batch.segments[0][0]]
        return {
            "scenario": self.sources[p.source].label,
            "controller": p.controller,
            "profile": p.profile,
        }

    def to_json(self) -> str:
        d = asdict(self)
        d["version"] = PLAN_VERSION
        return json.dumps(d, indent=1, sort_keys=True)

    @staticmethod
    def from_json(text: str, where: Path) -> "Plan":
        try:
            d = json.loads(text)
            if d.pop("version", None) != PLAN_VERSION:
                raise SweepError(f"{where}: written by another version of the sweep package; use a new --out")
            d["sources"] = [Source(**s) for s in d["sources"]]
            d["points"] = [Point(**p) for p in d["points"]]
            d["batches"] = [
                Batch(index=b["index"], segments=tuple(tuple(s) for s in b["segments"])) for b in d["batches"]
            ]
            return Plan(**d)
        except (KeyError, TypeError, ValueError) as e:
            if isinstance(e, SweepError):
                raise
            raise SweepError(f"{where}: not a sweep plan ({e}); use a new --out") from None


def sweep_hash(sweep: Sweep) -> str:
    return hashlib.sha256(sweep.text.encode("utf-8")).hexdigest()


# ---- scenarios ------------------------------------------------------------------------------


def find_cli() -> str:
    """The sph-swarm binary: $SPH_SWARM_CLI, else `sph-swarm` on PATH."""
    exe = os.environ.get("SPH_SWARM_CLI") or shutil.which("sph-swarm")
    if not exe or not os.path.exists(exe):
        raise SweepError(
            "[[axes.generated]] needs the sph-swarm command line (`sph-swarm fields generate`): "
            "set SPH_SWARM_CLI to the binary (target/release/sph-swarm) or put sph-swarm on PATH"
        )
    return exe


def generate_fields(sweep: Sweep, out: Path) -> list[Path]:
    """Write each [[axes.generated]] family into OUT/fields/<family>-s<seed>-n<count>/ with
    `sph-swarm fields generate` (deterministic per family and seed; kept on a rerun)."""
    files: list[Path] = []
    for g in sweep.generated:
        d = out / "fields" / f"{g.family}-s{g.seed}-n{g.count}"
        have = sorted(d.glob("*.toml")) if d.is_dir() else []
        if len(have) != g.count:
            exe = find_cli()
            tmp = Path(tempfile.mkdtemp(prefix=".fields-", dir=out))
            cmd = [exe, "fields", "generate", "--family", g.family, "--count", str(g.count)]
            cmd += ["--seed", str(g.seed), "--out", str(tmp)]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                shutil.rmtree(tmp, ignore_errors=True)
                raise SweepError(f"{sweep.path}: axes.generated {g.family}: {' '.join(cmd)} failed: {r.stderr.strip()}")
            d.parent.mkdir(parents=True, exist_ok=True)
            shutil.rmtree(d, ignore_errors=True)
            os.replace(tmp, d)
            have = sorted(d.glob("*.toml"))
        files.extend(have)
    return files


def resolve_sources(sweep: Sweep, out: Path) -> list[Source]:
    """Every scenario of the sweep: built-in names, files and folders (every *.toml, sorted)
    relative to the sweep file's folder, then the generated families."""
    import sph_swarm

    builtins = set(sph_swarm.scenario_names())
    base = sweep.path.parent
    paths: list[Path] = []
    names: list[str] = []
    for s in sweep.scenarios:
        if s in builtins:
            names.append(s)
            continue
        p = Path(s) if Path(s).is_absolute() else base / s
        if p.is_dir():
            found = sorted(p.glob("*.toml"))
            if not found:
                raise SweepError(f"{sweep.path}: key `axes.scenarios`: folder {p} has no .toml file")
            paths.extend(found)
        elif p.is_file():
            paths.append(p)
        else:
            raise SweepError(
                f"{sweep.path}: key `axes.scenarios`: `{s}` is neither a built-in scenario "
                f"({', '.join(sorted(builtins))}) nor a file or folder (looked for {p})"
            )
    paths.extend(generate_fields(sweep, out))
    sources = [Source(label=n, ref=n) for n in names]
    for p in paths:
        try:
            label = sph_swarm.load_scenario(str(p)).name
        except sph_swarm.ScenarioError as e:
            raise SweepError(f"{sweep.path}: key `axes.scenarios`: {e}") from None
        sources.append(Source(label=label, ref=str(p), text=p.read_text(encoding="utf-8")))
    labels = [s.label for s in sources]
    for lab in labels:
        if labels.count(lab) > 1:
            raise SweepError(f"{sweep.path}: key `axes.scenarios`: two scenarios are named `{lab}`")
    return sources


# ---- parameter points -----------------------------------------------------------------------


def _unit_points(sweep: Sweep) -> tuple[list[list[float]], Optional[dict[str, Any]]]:
    """Points of a random / Sobol / Morris design in the unit cube (Morris: in the bounds)."""
    d = sweep.design
    params = sweep.parameters
    if d.kind == "random":
        import numpy as np

        return np.random.default_rng(d.seed).random((d.samples, len(params))).tolist(), None
    if d.kind == "sobol":
        from scipy.stats import qmc  # type: ignore[import-untyped]

        if d.samples & (d.samples - 1):
            raise SweepError(
                f"{sweep.path}: key `design.samples`: a Sobol design takes a power of two, got {d.samples}"
            )
        return qmc.Sobol(len(params), scramble=True, seed=d.seed).random(d.samples).tolist(), None
    # Morris elementary effects (SALib): `samples` trajectories of len(params) + 1 points.
    from SALib.sample import morris  # type: ignore[import-untyped]

    problem = {
        "num_vars": len(params),
        "names": [q.key for q in params],
        "bounds": [[q.min, q.max] for q in params],
    }
    x = morris.sample(problem, N=d.samples, num_levels=d.levels, seed=d.seed)
    return x.tolist(), dict(problem, num_levels=d.levels)


def param_points(sweep: Sweep) -> tuple[list[tuple[dict[str, Value], Optional[str]]], Optional[dict[str, Any]]]:
    """Every parameter setting of the design, with the key a one-at-a-time point moves."""
    params = sweep.parameters
    kind = sweep.design.kind
    if kind == "grid":
        combos = itertools.product(*(q.grid_values() for q in params))
        return [({q.key: v for q, v in zip(params, c)}, None) for c in combos], None
    if kind == "one-at-a-time":
        pts: list[tuple[dict[str, Value], Optional[str]]] = [({}, None)]
        for q in params:
            pts.extend(({q.key: v}, q.key) for v in q.grid_values())
        return pts, None
    unit, problem = _unit_points(sweep)
    out: list[tuple[dict[str, Value], Optional[str]]] = []
    for row in unit:
        vals: dict[str, Value] = {}
        for q, u in zip(params, row):
            assert q.min is not None and q.max is not None
            v = u if kind == "morris" else q.min + (q.max - q.min) * u
            vals[q.key] = q.scale_value(v)
        out.append((vals, None))
    return out, problem


def _type_name(params: Sequence[Parameter], key: str) -> str:
    q = next(q for q in params if q.key == key)
    if q.integer:
        return "int"
    if q.values is None:
        return "float"
    v = q.values[0]
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, str):
        return "str"
    return "int" if all(isinstance(x, int) for x in q.values) else "float"


def _set(d: dict[str, Any], path: Sequence[str], value: Any) -> None:
    for k in path[:-1]:
        d = d.setdefault(k, {})
    d[path[-1]] = value


def overrides(point: Point) -> tuple[dict[str, Any], dict[str, Any]]:
    """The point's (scenario_overrides, profile_overrides) for `sph_swarm.run_trials`.

    `controller.<path>` goes to the scenario's `[controllers.<name>]` table, `scenario.<path>`
    to the scenario's tables, `profile.<field>` to the profile; `profile.latency` also sets
    the compensator's `nominal_latency` unless that is swept too (the command line's
    `--latency` rule: a deployment configures the latency of its link)."""
    scen: dict[str, Any] = {}
    prof: dict[str, Any] = {}
    for key, v in point.params.items():
        ns, *path = key.split(".")
        if ns == "controller":
            _set(scen, ["controllers", point.controller, *path], v)
        elif ns == "scenario":
            _set(scen, path, v)
        else:
            _set(prof, path, v)
    if "profile.latency" in point.params and "profile.nominal_latency" not in point.params:
        prof["nominal_latency"] = point.params["profile.latency"]
    return scen, prof


def check_controller_keys(sweep: Sweep) -> None:
    """Each `controller.<path>` must name a parameter of every controller of the sweep."""
    import sph_swarm

    for c in sweep.controllers:
        if c not in sph_swarm.controller_names():
            raise SweepError(
                f"{sweep.path}: key `axes.controllers`: unknown controller `{c}` "
                f"(expected one of {', '.join(sph_swarm.controller_names())})"
            )
        defaults = sph_swarm.default_params(c)
        for q in sweep.parameters:
            if q.namespace != "controller":
                continue
            node: Any = defaults
            for part in q.path:
                if not isinstance(node, dict) or part not in node:
                    raise SweepError(
                        f"{sweep.path}: key `parameter.key`: controller `{c}` has no parameter "
                        f"`{'.'.join(q.path)}` (`sph-swarm params --controller {c}` lists them)"
                    )
                node = node[part]


# ---- the plan -------------------------------------------------------------------------------


def run_point(source: Source, point: Point, first_seed: int, count: int, scratch: Path) -> Any:
    """`sph_swarm.run_trials` for `count` trials of `point` from `first_seed`, one thread."""
    import sph_swarm

    ref = source.ref
    if source.text is not None:
        # The file's text, written once per worker under a name from its hash.
        digest = hashlib.sha256(source.text.encode("utf-8")).hexdigest()[:16]
        path = scratch / f"scenario-{digest}.toml"
        if not path.exists():
            scratch.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(source.text, encoding="utf-8")
            os.replace(tmp, path)
        ref = str(path)
    scen, prof = overrides(point)
    return sph_swarm.run_trials(
        ref,
        point.controller,
        trials=count,
        seed=first_seed,
        profile=point.profile,
        threads=1,
        scenario_overrides=scen or None,
        profile_overrides=prof or None,
    )


def make_plan(sweep: Sweep, out: Path, log: Any = None) -> Plan:
    """Expand the sweep, check every point (a zero-trial run through the Rust validation),
    time pilot trials per controller and cut the trials into batches."""
    import sph_swarm

    check_controller_keys(sweep)
    sources = resolve_sources(sweep, out)
    settings, problem = param_points(sweep)
    points: list[Point] = []
    for si, _ in enumerate(sources):
        for c in sweep.controllers:
            for prof in sweep.profiles:
                for k, (vals, varied) in enumerate(settings):
                    points.append(Point(len(points), si, c, prof, vals, varied, k))
    scratch = Path(tempfile.mkdtemp(prefix="sph-sweep-"))
    try:
        for p in points:
            try:
                run_point(sources[p.source], p, sweep.seed, 0, scratch)
            except (sph_swarm.SphSwarmError, ValueError) as e:
                raise SweepError(
                    f"{sweep.path}: point {sources[p.source].label} / {p.controller} / {p.profile} "
                    f"{p.params}: {e}"
                ) from None
        # Batch size: per controller, one pilot trial at each of up to PILOT_POINTS of its
        # points spread evenly over the sweep, timed on this machine (one thread); a task gets
        # floor(task_seconds / mean pilot time) trials, at least one.
        seconds: dict[str, float] = {}
        for c in sweep.controllers:
            mine = [p for p in points if p.controller == c]
            picks = [mine[i * len(mine) // min(PILOT_POINTS, len(mine))] for i in range(min(PILOT_POINTS, len(mine)))]
            t0 = time.perf_counter()
            for p in picks:
                run_point(sources[p.source], p, sweep.seed, 1, scratch)
            seconds[c] = max((time.perf_counter() - t0) / len(picks), 1e-4)
            if log:
                log(f"pilot: {len(picks)} {c} trials took {seconds[c]:.3f} s each on average")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    per_task = {c: max(1, int(sweep.task_seconds / s)) for c, s in seconds.items()}
    batches: list[Batch] = []
    segs: list[tuple[int, int, int]] = []
    room = 0
    key = None
    for p in points:
        part = (p.source, p.controller, p.profile)
        if part != key and segs:
            batches.append(Batch(len(batches), tuple(segs)))
            segs = []
        key = part
        if not segs:
            room = per_task[p.controller]
        seed, left = sweep.seed, sweep.trials
        while left:
            n = min(left, room)
            segs.append((p.index, seed, n))
            seed, left, room = seed + n, left - n, room - n
            if room == 0:
                batches.append(Batch(len(batches), tuple(segs)))
                segs, room = [], per_task[p.controller]
    if segs:
        batches.append(Batch(len(batches), tuple(segs)))
    keys = [q.key for q in sweep.parameters]
    return Plan(
        sweep_name=sweep.name,
        sweep_hash=sweep_hash(sweep),
        seed=sweep.seed,
        trials=sweep.trials,
        sources=sources,
        points=points,
        batches=batches,
        param_keys=keys,
        param_types={k: _type_name(sweep.parameters, k) for k in keys},
        seconds_per_trial=seconds,
        batch_trials=per_task,
        morris_problem=problem,
    )
