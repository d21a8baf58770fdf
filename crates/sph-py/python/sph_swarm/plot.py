"""Plots of simulated trials with matplotlib (an optional dependency).

Install it with the ``plot`` extra: ``pip install ./crates/sph-py[plot]``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, Union

from sph_swarm._sph_swarm import ROBOT_RADIUS, Simulation, Trial

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["trajectories"]

#: The colours of the paper's Fig. 4.
OBSTACLE_COLOUR = "black"
START_GOAL_COLOUR = "lime"
TRAJECTORY_COLOUR = "blue"
FINAL_COLOUR = "red"
COLLISION_COLOUR = "magenta"


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "sph_swarm.plot needs matplotlib: pip install 'sph-swarm[plot]' "
            "(from a checkout: pip install './crates/sph-py[plot]')"
        ) from e
    return plt


def trajectories(trial: Union[Trial, Simulation], ax: Optional[Axes] = None) -> Axes:
    """Draw a trial as the paper's Fig. 4 and return the axes.

    Obstacles are black, the start area and the goal disc lime green, every robot's path
    (body centre, every control cycle) blue, the final positions red (to scale, the 45 mm
    cap) and the collision points the controller inferred magenta.

    trial: a Trial with a trajectory (from Simulation.run(), Simulation.record(), or
    run_trials(..., record_trajectory=True)), or a Simulation (drawn as it is now).
    ax: the matplotlib axes to draw into (default: a new figure's).
    """
    from matplotlib.patches import Circle, Polygon, Rectangle

    if isinstance(trial, Simulation):
        trial = trial.record()
    if not isinstance(trial, Trial):
        raise TypeError(f"trial must be a Trial or a Simulation, got {type(trial).__name__}")
    path = trial.trajectory
    if path is None:
        raise ValueError(
            "the trial has no trajectory: use Simulation.run() or run_trials(..., record_trajectory=True)"
        )
    scenario = trial.scenario
    if ax is None:
        _, ax = _pyplot().subplots(figsize=(5, 5))
    width, height = scenario.field_size
    ax.add_patch(Rectangle((0, 0), width, height, fill=False, edgecolor=OBSTACLE_COLOUR, linewidth=2))
    (x0, y0), (x1, y1) = scenario.start_area
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color=START_GOAL_COLOUR, alpha=0.35, linewidth=0))
    ax.add_patch(Circle(tuple(scenario.goal), scenario.goal_radius, color=START_GOAL_COLOUR, alpha=0.35))
    for outline in scenario.obstacles:
        ax.add_patch(Polygon(outline, closed=True, color=OBSTACLE_COLOUR))
    for robot in range(path.shape[1]):
        ax.plot(path[:, robot, 0], path[:, robot, 1], color=TRAJECTORY_COLOUR, linewidth=0.8)
    for p in trial.final_positions:
        ax.add_patch(Circle(tuple(p), ROBOT_RADIUS, color=FINAL_COLOUR))
    pts = trial.collision_points
    if len(pts):
        ax.scatter(pts[:, 0], pts[:, 1], color=COLLISION_COLOUR, marker="x", s=12, linewidths=1, zorder=3)
    ax.set_xlim(0, width)
    ax.set_ylim(0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    outcome = f"goal in {trial.time_to_goal:.1f} s" if trial.success else "no success"
    ax.set_title(f"{scenario.name}, seed {trial.seed}: {outcome}")
    return ax

