"""The plots and tables of docs/robustness.md from sweep results (sph_swarm.sweep).

    python examples/sweeps/robustness.py heatmap runs/link --x profile.latency --out docs/img/robust-latency.svg
    python examples/sweeps/robustness.py tornado runs/gains --out docs/img/robust-gains-tornado.svg
    python examples/sweeps/robustness.py morris runs/screening --out docs/img/robust-morris.svg

Each prints a Markdown table (reachability as successes/trials, median time to goal) to stdout.
Needs the `sweep` and `plot` extras (pyarrow, SALib, matplotlib).
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict
from pathlib import Path
from typing import Any

import sph_swarm.sweep


def load(out: Path) -> list[dict[str, Any]]:
    return sph_swarm.sweep.read(out).to_pylist()


def fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    return "default" if v is None else str(v)


def cell(rows: list[dict[str, Any]]) -> tuple[int, int, float | None]:
    ok = [r for r in rows if r["success"]]
    times = [r["time_to_goal_s"] for r in ok]
    return len(ok), len(rows), statistics.median(times) if times else None


def heatmap(a: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = load(a.sweep)
    groups: dict[tuple[str, str], dict[Any, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    xs: set[Any] = set()
    for r in rows:
        if a.x not in r:
            raise SystemExit(f"{a.sweep}: no column `{a.x}`")
        if r.get("varied") not in (None, a.x) and a.x != "":
            continue
        groups[(r["controller"], r["scenario"])][r[a.x]].append(r)
        xs.add(r[a.x])
    xvals = sorted(xs, key=lambda v: (v is not None, v if v is not None else 0))
    keys = sorted(groups)
    grid = [[(lambda c: c[0] / c[1] if c[1] else float("nan"))(cell(groups[k].get(x, []))) for x in xvals] for k in keys]
    fig, ax = plt.subplots(figsize=(1.1 * len(xvals) + 3, 0.35 * len(keys) + 1.5))
    im = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis", aspect="auto")
    ax.set_xticks(range(len(xvals)), [fmt(x) for x in xvals])
    ax.set_yticks(range(len(keys)), [f"{c} / {s}" for c, s in keys])
    for i, k in enumerate(keys):
        for j, x in enumerate(xvals):
            n_ok, n, _ = cell(groups[k].get(x, []))
            if n:
                ax.text(j, i, f"{n_ok}/{n}", ha="center", va="center", fontsize=7, color="w" if n_ok / n < 0.6 else "k")
    ax.set_xlabel(a.label or a.x)
    ax.set_title(a.title or f"reachability against {a.x}")
    fig.colorbar(im, ax=ax, label="reachability")
    fig.tight_layout()
    fig.savefig(a.out)
    print(f"| controller / field | " + " | ".join(fmt(x) for x in xvals) + " |")
    print("|---|" + "---|" * len(xvals))
    for k in keys:
        cells = []
        for x in xvals:
            n_ok, n, t = cell(groups[k].get(x, []))
            cells.append(f"{n_ok}/{n}" + (f", {t:.1f} s" if t is not None else "") if n else "–")
        print(f"| {k[0]} / {k[1]} | " + " | ".join(cells) + " |")


def tornado(a: argparse.Namespace) -> None:
    """One-at-a-time results: reachability (all fields together) at each value of each
    parameter, with the baseline; the bar of a parameter spans its lowest and highest value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = load(a.sweep)
    base = [r for r in rows if r["varied"] is None]
    b_ok, b_n, b_t = cell(base)
    by: dict[str, dict[Any, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r["varied"] is not None:
            by[r["varied"]][r[r["varied"]]].append(r)
    print(f"baseline (defaults): {b_ok}/{b_n}" + (f", median {b_t:.1f} s" if b_t else ""))
    print()
    print("| parameter | value: reached, median time |")
    print("|---|---|")
    spans = []
    for key in by:
        vals = sorted(by[key])
        parts = []
        rates = []
        for v in vals:
            n_ok, n, t = cell(by[key][v])
            rates.append(n_ok / n)
            parts.append(f"{fmt(v)}: {n_ok}/{n}" + (f", {t:.1f} s" if t is not None else ""))
        print(f"| `{key}` | " + "; ".join(parts) + " |")
        lo_v, hi_v = vals[0], vals[-1]
        spans.append((key, rates[0], rates[-1], lo_v, hi_v, min(rates)))
    ref = b_ok / b_n
    # Sorted by the worst reachability over the parameter's values, the largest drop on top.
    spans.sort(key=lambda s: -s[5])
    fig, ax = plt.subplots(figsize=(7, 0.6 * len(spans) + 1.2))
    for i, (key, lo, hi, lo_v, hi_v, worst) in enumerate(spans):
        ax.barh(i, worst - ref, left=ref, height=0.8, color="0.85", label="worst value" if i == 0 else None)
        ax.barh(i + 0.15, lo - ref, left=ref, height=0.3, color="tab:blue", label="lowest value" if i == 0 else None)
        ax.barh(i - 0.15, hi - ref, left=ref, height=0.3, color="tab:orange", label="highest value" if i == 0 else None)
        ax.text(min(worst, ref) - 0.01, i, fmt(lo_v) + " / " + fmt(hi_v), ha="right", va="center", fontsize=7)
    ax.axvline(ref, color="k", lw=1)
    ax.set_yticks(range(len(spans)), [s[0].split(".", 1)[1] for s in spans])
    ax.set_xlim(max(0.0, min(s[5] for s in spans) - 0.25), 1.02)
    ax.set_xlabel(f"reachability (baseline at the defaults: {ref:.2f})")
    ax.set_title(a.title or "one at a time around the defaults")
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    fig.savefig(a.out)


def morris(a: argparse.Namespace) -> None:
    """Morris elementary effects (SALib) of reachability and of the time to goal (the time
    limit for a failed trial), averaged over the fields and seeds of each sample point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from SALib.analyze import morris as analyze

    plan = json.loads((a.sweep / "plan.json").read_text())
    problem = dict(plan["morris_problem"])
    levels = int(problem.pop("num_levels"))
    names = problem["names"]
    rows = load(a.sweep)
    # One output per design row (`setting`, SALib's sample order): the mean over the fields
    # and seeds that ran it; a failed trial counts the time limit as its time.
    by: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        by[r["setting"]].append(r)
    order = sorted(by)
    values = {p["setting"]: p["params"] for p in plan["points"]}
    x = np.array([[values[k][n] for n in names] for k in order], dtype=float)
    reach = np.array([np.mean([r["success"] for r in by[k]]) for k in order])
    tt = np.array(
        [np.mean([r["time_to_goal_s"] if r["success"] else r["sim_time_s"] for r in by[k]]) for k in order]
    )
    n_samples = len(order)
    res_r = analyze.analyze(problem, x, reach, num_levels=levels, seed=0)
    res_t = analyze.analyze(problem, x, tt, num_levels=levels, seed=0)
    idx = np.argsort(res_r["mu_star"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 0.45 * len(names) + 1.5), sharey=True)
    for ax, res, what in ((axes[0], res_r, "reachability"), (axes[1], res_t, "time to goal or limit, s")):
        ax.barh(range(len(names)), np.asarray(res["mu_star"])[idx], xerr=np.asarray(res["mu_star_conf"])[idx], color="tab:blue")
        ax.set_xlabel(f"Morris μ* of {what}")
    axes[0].set_yticks(range(len(names)), [names[i] for i in idx])
    fig.suptitle(a.title or "global screening (Morris) over generated fields")
    fig.tight_layout()
    fig.savefig(a.out)
    print(f"{len(rows)} trials, {n_samples} sample points, mean reachability {reach.mean():.2f}")
    print()
    print("| parameter | μ* reach (± conf) | σ reach | μ* time, s (± conf) | σ time, s |")
    print("|---|---|---|---|---|")
    for i in idx[::-1]:
        print(
            f"| `{names[i]}` | {res_r['mu_star'][i]:.3f} (± {res_r['mu_star_conf'][i]:.3f}) | {res_r['sigma'][i]:.3f} "
            f"| {res_t['mu_star'][i]:.1f} (± {res_t['mu_star_conf'][i]:.1f}) | {res_t['sigma'][i]:.1f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    h = sub.add_parser("heatmap", help="reachability over one axis, per controller and field")
    h.add_argument("sweep", type=Path)
    h.add_argument("--x", required=True, help="the column on the x axis (a parameter key)")
    h.add_argument("--label")
    h.add_argument("--title")
    h.add_argument("--out", type=Path, required=True)
    h.set_defaults(fn=heatmap)
    t = sub.add_parser("tornado", help="a one-at-a-time sweep's tornado chart")
    t.add_argument("sweep", type=Path)
    t.add_argument("--title")
    t.add_argument("--out", type=Path, required=True)
    t.set_defaults(fn=tornado)
    m = sub.add_parser("morris", help="a Morris sweep's elementary effects")
    m.add_argument("sweep", type=Path)
    m.add_argument("--title")
    m.add_argument("--out", type=Path, required=True)
    m.set_defaults(fn=morris)
    a = ap.parse_args()
    a.fn(a)


if __name__ == "__main__":
    main()
