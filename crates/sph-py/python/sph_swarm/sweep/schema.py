"""The sweep file: a TOML document naming the axes of a sweep (docs/sweeps.md).

Every table refuses keys it does not know, and every error names the file, the key and
what was expected, so a typo stops the sweep before it starts instead of running the
wrong study.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

if sys.version_info >= (3, 11):
    import tomllib
else:  # the `sweep` extra installs tomli, tomllib's original, on older Pythons
    import tomli as tomllib

Value = Union[int, float, bool, str]

#: Parameter designs: how the `[[parameter]]` axes combine into points.
DESIGNS = ("grid", "one-at-a-time", "random", "sobol", "morris")
#: Where a parameter key goes: the controller's parameters (through the scenario's
#: `[controllers.<name>]` table), the scenario's tables, or the robot profile's fields.
NAMESPACES = ("controller", "scenario", "profile")


class SweepError(ValueError):
    """A sweep file that cannot be run; the message names the file and the key."""


@dataclass(frozen=True)
class Generated:
    """A family of generated fields: `sph-swarm fields generate` (docs/fields.md)."""

    family: str
    count: int
    seed: int


@dataclass(frozen=True)
class Parameter:
    """One parameter axis: explicit values, or a range [min, max] (grid: `steps` points)."""

    key: str
    values: tuple[Value, ...] | None = None
    min: float | None = None
    max: float | None = None
    steps: int | None = None
    integer: bool = False

    @property
    def namespace(self) -> str:
        return self.key.split(".", 1)[0]

    @property
    def path(self) -> tuple[str, ...]:
        return tuple(self.key.split(".")[1:])

    def grid_values(self) -> tuple[Value, ...]:
        """The values of a grid or one-at-a-time design."""
        if self.values is not None:
            return self.values
        assert self.min is not None and self.max is not None and self.steps is not None
        if self.steps == 1:
            raw = [self.min]
        else:
            raw = [self.min + (self.max - self.min) * i / (self.steps - 1) for i in range(self.steps)]
        return tuple(self.scale_value(v) for v in raw)

    def scale_value(self, v: float) -> Value:
        """A value in [min, max] as the axis stores it (rounded for integer axes)."""
        if self.integer:
            return int(round(v))
        # Twelve significant digits: the value written to the results reads back the same.
        return float(f"{v:.12g}")


@dataclass(frozen=True)
class Design:
    kind: str = "grid"
    samples: int = 0
    seed: int = 0
    levels: int = 4


@dataclass(frozen=True)
class Sweep:
    """A parsed, checked sweep file."""

    path: Path
    text: str
    name: str
    trials: int
    seed: int
    task_seconds: float
    controllers: tuple[str, ...]
    profiles: tuple[str, ...]
    scenarios: tuple[str, ...]
    generated: tuple[Generated, ...]
    design: Design
    parameters: tuple[Parameter, ...] = field(default=())


def _err(path: Path, key: str, msg: str) -> SweepError:
    return SweepError(f"{path}: key `{key}`: {msg}")


def _table(path: Path, doc: Any, key: str, known: dict[str, str]) -> dict[str, Any]:
    if not isinstance(doc, dict):
        raise _err(path, key, f"expected a table, got {type(doc).__name__}")
    for k in doc:
        if k not in known:
            where = f"{key}.{k}" if key else k
            expected = ", ".join(f"`{n}`" for n in known)
            raise _err(path, where, f"unknown key (expected one of {expected})")
    return doc


def _int(path: Path, key: str, v: Any, lo: int, hi: int = 2**63 - 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise _err(path, key, f"expected an integer in {lo}..={hi}, got {v!r}")
    return v


def _num(path: Path, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _err(path, key, f"expected a finite number, got {v!r}")
    return float(v)


def _str_list(path: Path, key: str, v: Any, default: tuple[str, ...] | None = None) -> tuple[str, ...]:
    if v is None and default is not None:
        return default
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not v or not all(isinstance(s, str) and s for s in v):
        raise _err(path, key, f"expected a non-empty list of strings, got {v!r}")
    if len(set(v)) != len(v):
        raise _err(path, key, f"a value is listed twice in {v!r}")
    return tuple(v)


def _parameter(path: Path, i: int, doc: Any, kind: str) -> Parameter:
    where = f"parameter[{i}]"
    known = {
        "key": "dotted parameter path",
        "values": "list",
        "min": "number",
        "max": "number",
        "steps": "int",
        "integer": "bool",
    }
    t = _table(path, doc, where, known)
    key = t.get("key")
    if not isinstance(key, str) or key.count(".") < 1 or not all(key.split(".")):
        raise _err(
            path, f"{where}.key", f"expected a dotted key like `controller.h`, got {key!r}"
        )
    if key.split(".", 1)[0] not in NAMESPACES:
        raise _err(
            path,
            f"{where}.key",
            f"`{key}` must start with one of {', '.join(n + '.' for n in NAMESPACES)}",
        )
    integer = t.get("integer", False)
    if not isinstance(integer, bool):
        raise _err(path, f"{where}.integer", f"expected true or false, got {integer!r}")
    if "values" in t:
        if any(k in t for k in ("min", "max", "steps")):
            raise _err(path, f"{where}.values", "give either `values` or `min`/`max`, not both")
        vals = t["values"]
        if not isinstance(vals, list) or not vals:
            raise _err(path, f"{where}.values", f"expected a non-empty list, got {vals!r}")
        for v in vals:
            if not isinstance(v, (int, float, bool, str)) or (
                isinstance(v, float) and not math.isfinite(v)
            ):
                raise _err(path, f"{where}.values", f"expected numbers, booleans or strings, got {v!r}")
        kinds = {bool if isinstance(v, bool) else (float if isinstance(v, (int, float)) else str) for v in vals}
        if len(kinds) > 1:
            raise _err(path, f"{where}.values", f"mixed value types in {vals!r}")
        if kind in ("random", "sobol", "morris"):
            raise _err(path, f"{where}.values", f"the `{kind}` design draws from `min`/`max`, not `values`")
        return Parameter(key=key, values=tuple(vals), integer=integer)
    if "min" not in t or "max" not in t:
        raise _err(path, where, "expected `values`, or `min` and `max`")
    lo, hi = _num(path, f"{where}.min", t["min"]), _num(path, f"{where}.max", t["max"])
    if not lo <= hi:
        raise _err(path, f"{where}.max", f"expected max >= min, got {hi} < {lo}")
    steps = None
    if kind in ("grid", "one-at-a-time"):
        if "steps" not in t:
            raise _err(path, f"{where}.steps", f"a `{kind}` range needs `steps` (points from min to max)")
        steps = _int(path, f"{where}.steps", t["steps"], 1, 10_000)
    elif "steps" in t:
        raise _err(path, f"{where}.steps", f"the `{kind}` design draws values; `steps` is for grids")
    return Parameter(key=key, min=lo, max=hi, steps=steps, integer=integer)


def parse(path: Union[str, os.PathLike[str]], text: str | None = None) -> Sweep:
    """Read and check a sweep file; SweepError names the file and the key of any problem."""
    p = Path(path)
    if text is None:
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as e:
            raise SweepError(f"{p}: cannot read the sweep file: {e.strerror or e}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{p}: not valid TOML: {e}") from None
    top = _table(p, doc, "", {"sweep": "", "axes": "", "design": "", "parameter": ""})
    if "sweep" not in top:
        raise _err(p, "sweep", "missing the [sweep] table")
    if "axes" not in top:
        raise _err(p, "axes", "missing the [axes] table")
    sw = _table(
        p, top["sweep"], "sweep", {"name": "", "trials": "", "seed": "", "task_seconds": ""}
    )
    name = sw.get("name")
    if not isinstance(name, str) or not name or any(c in name for c in "/\\\0"):
        raise _err(p, "sweep.name", f"expected a name without slashes, got {name!r}")
    trials = _int(p, "sweep.trials", sw.get("trials", 1), 1, 1_000_000)
    seed = _int(p, "sweep.seed", sw.get("seed", 0), 0)
    task_seconds = _num(p, "sweep.task_seconds", sw.get("task_seconds", 1.0))
    if not 0.01 <= task_seconds <= 3600:
        raise _err(p, "sweep.task_seconds", f"expected 0.01 to 3600 s, got {task_seconds}")

    axes = _table(
        p,
        top["axes"],
        "axes",
        {"controllers": "", "profiles": "", "scenarios": "", "generated": ""},
    )
    controllers = _str_list(p, "axes.controllers", axes.get("controllers"))
    profiles = _str_list(p, "axes.profiles", axes.get("profiles"), ("ideal",))
    for prof in profiles:
        if prof not in ("ideal", "toio"):
            raise _err(p, "axes.profiles", f"unknown robot profile `{prof}`: expected `ideal` or `toio`")
    scenarios: tuple[str, ...] = ()
    if "scenarios" in axes:
        scenarios = _str_list(p, "axes.scenarios", axes["scenarios"])
    gen: list[Generated] = []
    raw_gen = axes.get("generated", [])
    if not isinstance(raw_gen, list):
        raise _err(p, "axes.generated", "expected an array of tables ([[axes.generated]])")
    for i, g in enumerate(raw_gen):
        where = f"axes.generated[{i}]"
        t = _table(p, g, where, {"family": "", "count": "", "seed": ""})
        fam = t.get("family")
        if fam not in ("walls", "pockets", "forest", "maze", "mixed", "all"):
            raise _err(
                p, f"{where}.family", f"expected walls, pockets, forest, maze, mixed or all, got {fam!r}"
            )
        gen.append(
            Generated(
                family=fam,
                count=_int(p, f"{where}.count", t.get("count"), 1, 100_000),
                seed=_int(p, f"{where}.seed", t.get("seed", 0), 0),
            )
        )
    if not scenarios and not gen:
        raise _err(p, "axes.scenarios", "name at least one scenario or [[axes.generated]] family")

    d = _table(p, top.get("design", {}), "design", {"kind": "", "samples": "", "seed": "", "levels": ""})
    kind = d.get("kind", "grid")
    if kind not in DESIGNS:
        raise _err(p, "design.kind", f"expected one of {', '.join(DESIGNS)}, got {kind!r}")
    samples = 0
    if kind in ("random", "sobol", "morris"):
        what = "trajectories" if kind == "morris" else "points"
        if "samples" not in d:
            raise _err(p, "design.samples", f"the `{kind}` design needs `samples` ({what})")
        samples = _int(p, "design.samples", d["samples"], 1, 1_000_000)
    elif "samples" in d:
        raise _err(p, "design.samples", f"a `{kind}` design takes its points from the axes")
    levels = _int(p, "design.levels", d.get("levels", 4), 2, 1000)
    design = Design(kind=kind, samples=samples, seed=_int(p, "design.seed", d.get("seed", 0), 0), levels=levels)

    raw_params = top.get("parameter", [])
    if not isinstance(raw_params, list):
        raise _err(p, "parameter", "expected an array of tables ([[parameter]])")
    params = tuple(_parameter(p, i, t, kind) for i, t in enumerate(raw_params))
    keys = [q.key for q in params]
    for k in keys:
        if keys.count(k) > 1:
            raise _err(p, "parameter", f"`{k}` is swept twice")
    if kind != "grid" and not params:
        raise _err(p, "parameter", f"the `{kind}` design needs at least one [[parameter]]")
    return Sweep(
        path=p,
        text=text,
        name=name,
        trials=trials,
        seed=seed,
        task_seconds=task_seconds,
        controllers=controllers,
        profiles=profiles,
        scenarios=scenarios,
        generated=tuple(gen),
        design=design,
        parameters=params,
    )
