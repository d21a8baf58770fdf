"""Reproduce one row entry of the paper's Table I from Python, and draw its Fig. 4.

    pip install './crates/sph-py[plot]'
    python examples/table_row.py                       # dense_pillar x sph-obs, 50 trials
    python examples/table_row.py --scenario barricade --controller bound --trials 20

Runs the trials with the command line's protocol (trial k uses seed + k; the results equal
`sph-swarm run --scenario S --controller C --trials T --seed K --profile ideal --json F`),
prints reachability and mean time to goal, then re-runs the first successful trial (else the
first) step by step and saves the Fig. 4 picture of it.
"""

from __future__ import annotations

import argparse
import time

import matplotlib

matplotlib.use("Agg")  # files only, no display needed

import matplotlib.pyplot as plt  # noqa: E402

import sph_swarm  # noqa: E402
import sph_swarm.plot  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="dense_pillar", help="built-in name or .toml file")
    ap.add_argument("--controller", default="sph-obs", choices=sph_swarm.controller_names())
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0, help="base seed: trial k uses seed + k")
    ap.add_argument("--profile", default="ideal", choices=["ideal", "toio"])
    ap.add_argument("--out", default=None, help="plot file (default: fig4_<scenario>_<controller>.png)")
    args = ap.parse_args()

    scenario = sph_swarm.load_scenario(args.scenario)
    t0 = time.perf_counter()
    trials = sph_swarm.run_trials(
        scenario, args.controller, trials=args.trials, seed=args.seed, profile=args.profile
    )
    wall = time.perf_counter() - t0
    mean = f"{trials.mean_time:.2f} s" if trials.mean_time is not None else "-"
    print(f"Table I, {scenario.name} x {trials.controller} ({trials.profile} profile, seeds "
          f"{args.seed}..{args.seed + args.trials - 1}; {wall:.1f} s wall time)")
    print(f"  reachability {trials.successes}/{trials.trials} = {100 * trials.reachability:.0f}%, "
          f"mean time to goal {mean}")
    print(f"  mean path {trials.mean_path_length:.3f} m, mean collision points "
          f"{trials.mean_collision_points:.1f}, mean true contacts {trials.mean_true_contacts:.1f}, "
          f"valid trials {trials.valid_trials}/{trials.trials}")

    if not len(trials):
        return
    pick = next((r for r in trials.records if r.success), trials.records[0])
    # The same seed gives the same trial: re-run it with its trajectory.
    trial = sph_swarm.Simulation(scenario, args.controller, seed=pick.seed, profile=args.profile).run()
    assert trial.to_dict()["time_to_goal_s"] == pick.time_to_goal
    ax = sph_swarm.plot.trajectories(trial)
    ax.set_title(f"{scenario.name} / {trials.controller} / seed {trial.seed}")
    out = args.out or f"fig4_{scenario.name}_{trials.controller}.png"
    ax.figure.savefig(out, dpi=150, bbox_inches="tight")
    plt.close(ax.figure)
    print(f"  Fig. 4 of seed {trial.seed} saved to {out}")


if __name__ == "__main__":
    main()
