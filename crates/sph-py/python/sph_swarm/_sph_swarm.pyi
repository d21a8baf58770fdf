"""Type stubs of the private extension `sph_swarm._sph_swarm` (hand-written; checked by
`python -m mypy.stubtest sph_swarm._sph_swarm`)."""

import os
from typing import Any, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias, disjoint_base

__all__ = [
    "ROBOT_RADIUS",
    "Bound",
    "CommandedSimulation",
    "Controller",
    "InputError",
    "Orca",
    "ParameterError",
    "Rvo",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SimulationError",
    "SphController",
    "SphSwarmError",
    "Trial",
    "Trials",
    "__version__",
    "controller_names",
    "default_params",
    "load_scenario",
    "make_controller",
    "run_trials",
    "scenario_names",
]

__version__: str
#: Robot (cap) radius of the simulator, m.
ROBOT_RADIUS: float

# A float64 array, as every method returns.
_FloatArray: TypeAlias = npt.NDArray[np.float64]
# What array arguments accept: float64 or float32 arrays, or (nested) sequences of numbers.
_ArrayLike: TypeAlias = Union[npt.NDArray[np.floating[Any]], Sequence[Sequence[float]], Sequence[float]]

class SphSwarmError(Exception):
    """Base class of every error raised by sph_swarm."""

class ParameterError(SphSwarmError, ValueError):
    """An unknown, mistyped or out-of-range parameter; `.key` holds its dotted name."""

    key: Optional[str]

class InputError(SphSwarmError, ValueError):
    """An input array of the wrong shape, dtype or length, or with a NaN or infinite value."""

class ScenarioError(SphSwarmError):
    """A scenario name or file that cannot be used; `.file` and `.key` name the culprit."""

    file: str
    key: Optional[str]

class SimulationError(SphSwarmError):
    """A failure while setting up or running a simulation."""

@disjoint_base
class Controller:
    """A swarm controller: measured poses in, one command per robot out, once per cycle."""

    def step(
        self,
        positions: _ArrayLike,
        headings: _ArrayLike,
        *,
        contacts: Optional[_ArrayLike] = None,
        active: Optional[Union[npt.NDArray[np.bool_], Sequence[bool]]] = None,
        requested: bool = False,
        workspace: Optional[_ArrayLike] = None,
    ) -> tuple[_FloatArray, _FloatArray]:
        """One control cycle: (velocities (N, 2), wheel_speeds (N, 2) [left, right]), m/s."""
    def reset(self) -> None:
        """Forget all state, as if newly constructed."""
    @property
    def name(self) -> str:
        """The controller's name as the command line knows it."""
    @property
    def n_robots(self) -> int:
        """The number of robots."""
    @property
    def period(self) -> float:
        """The control period, s."""
    @property
    def uses_contacts(self) -> bool:
        """Whether step() reads `contacts`."""
    @property
    def params(self) -> dict[str, Any]:
        """The parameters as a (nested) dict."""
    @property
    def collision_points(self) -> _FloatArray:
        """The obstacle points inferred so far, (M, 2), m."""
    @property
    def goal(self) -> _FloatArray:
        """The goal, (2,), or per-robot goals, (N, 2), m."""
    @goal.setter
    def goal(self, goal: _ArrayLike) -> None: ...

@final
class SphController(Controller):
    """The SPH controller; with obstacle detection on, the paper's method."""

    def __new__(
        cls, n_robots: int, goal: _ArrayLike, *, obstacle_detection: bool = True, **params: Any
    ) -> SphController: ...

@final
class Bound(Controller):
    """The contact-based Bound baseline."""

    def __new__(cls, n_robots: int, goal: _ArrayLike, *, seed: int = 0, **params: Any) -> Bound: ...

@final
class Rvo(Controller):
    """The ORCA baseline among the robots."""

    def __new__(cls, n_robots: int, goal: _ArrayLike, **params: Any) -> Rvo: ...

def make_controller(
    name: str, n_robots: int, goal: _ArrayLike, *, seed: int = 0, **params: Any
) -> Controller:
    """Build a controller by name: "sph-obs", "sph-obs-paper", "sph", "rvo" or "bound"."""

def controller_names() -> list[str]:
    """The names make_controller accepts."""

def default_params(name: str) -> dict[str, Any]:
    """The default parameters of a controller, by name."""

@final
class Orca:
    """The ORCA crowd simulator of RVO2 2.0.3."""

    def __new__(
        cls,
        time_step: float,
        neighbor_dist: float,
        max_neighbors: int,
        time_horizon: float,
        time_horizon_obst: float,
        radius: float,
        max_speed: float,
    ) -> Orca: ...
    def add_agents(self, positions: _ArrayLike, velocities: Optional[_ArrayLike] = None) -> list[int]:
        """Add agents; returns their ids."""
    def add_obstacle(self, vertices: _ArrayLike) -> int:
        """Add a polygon obstacle (counter-clockwise); returns its first vertex id."""
    def add_bounding_obstacle(self, vertices: _ArrayLike) -> int:
        """Add a bounding polygon (clockwise, its outside blocked); returns its first vertex id."""
    def process_obstacles(self) -> None:
        """Build the obstacle tree now."""
    def set_pref_velocities(self, velocities: _ArrayLike) -> None:
        """Set every agent's preferred velocity, (N, 2), m/s."""
    def step(self) -> None:
        """One simulation step."""
    @property
    def positions(self) -> _FloatArray:
        """Agent positions, (N, 2), m."""
    @property
    def velocities(self) -> _FloatArray:
        """Agent velocities, (N, 2), m/s."""
    @property
    def pref_velocities(self) -> _FloatArray:
        """Agent preferred velocities, (N, 2), m/s."""
    @property
    def global_time(self) -> float:
        """Simulated time, s."""
    @property
    def time_step(self) -> float:
        """The time step, s."""
    @property
    def num_agents(self) -> int:
        """The number of agents."""
    def __len__(self) -> int: ...

_ScenarioLike: TypeAlias = Union["Scenario", str, os.PathLike[str]]
_ControllerLike: TypeAlias = Union[str, Controller]

@final
class Scenario:
    """A scenario: field, start area, goal, robots, physics and obstacles."""

    @property
    def name(self) -> str:
        """The name in results."""
    @property
    def source(self) -> str:
        """What the scenario was loaded from."""
    @property
    def description(self) -> str:
        """The free-text description."""
    @property
    def n_robots(self) -> int:
        """Number of robots."""
    @property
    def profile(self) -> str:
        """The robot profile the scenario names."""
    @property
    def time_limit(self) -> float:
        """Trial time limit, s."""
    @property
    def goal(self) -> _FloatArray:
        """The goal point, (2,), m."""
    @property
    def goal_radius(self) -> float:
        """The goal radius, m."""
    @property
    def field_size(self) -> tuple[float, float]:
        """(width, height) of the field, m."""
    @property
    def start_area(self) -> _FloatArray:
        """[[x_min, y_min], [x_max, y_max]], m."""
    @property
    def obstacles(self) -> list[_FloatArray]:
        """Obstacle outlines, one (K, 2) polygon per shape, m."""
    def to_dict(self) -> dict[str, Any]:
        """The whole scenario as a dict."""

def load_scenario(name_or_path: Union[str, os.PathLike[str]]) -> Scenario:
    """Load a built-in scenario by name, or a .toml file."""

def scenario_names() -> list[str]:
    """The built-in scenario names."""

@final
class Trial:
    """The record of one trial."""

    @property
    def seed(self) -> int:
        """The trial seed."""
    @property
    def success(self) -> bool:
        """Whether the trial succeeded."""
    @property
    def valid(self) -> bool:
        """False when the trial was invalid."""
    @property
    def invalid_reason(self) -> Optional[str]:
        """Why the trial is invalid."""
    @property
    def time_to_goal(self) -> Optional[float]:
        """Time to goal, s."""
    @property
    def formation(self) -> Optional[dict[str, Any]]:
        """Formation metrics (formation scenarios), else None."""
    @property
    def sim_time(self) -> float:
        """Simulated time at the end, s."""
    @property
    def path_lengths(self) -> _FloatArray:
        """Path length per robot, (N,), m."""
    @property
    def mean_path_length(self) -> float:
        """Mean path length, m."""
    @property
    def collision_points(self) -> _FloatArray:
        """Inferred collision points, (M, 2), m."""
    @property
    def true_contacts(self) -> int:
        """True contact onsets."""
    @property
    def true_wall_contacts(self) -> int:
        """True contact onsets with the walls."""
    @property
    def min_inter_robot_distance(self) -> float:
        """Smallest inter-robot distance, m."""
    @property
    def final_positions(self) -> _FloatArray:
        """Final body centres, (N, 2), m."""
    @property
    def max_centroid_departure(self) -> float:
        """Largest distance of the centroid outside the start rectangle, m."""
    @property
    def robots_in_goal_final(self) -> int:
        """Robots in the goal disc at the end."""
    @property
    def max_goal_excess_final(self) -> float:
        """Farthest robot's distance outside the goal disc at the end, m."""
    @property
    def first_all_in_goal(self) -> Optional[float]:
        """First time every robot was in the goal disc, s, or None."""
    @property
    def final_max_speed(self) -> float:
        """Largest robot speed over the last cycle, m/s."""
    @property
    def centroid_drift_final(self) -> float:
        """Centroid displacement over the last 10 s, m."""
    @property
    def failure_cause(self) -> Optional[str]:
        """The suite's failure cause, or None for a success."""
    @property
    def trajectory(self) -> Optional[_FloatArray]:
        """Body centres every cycle, (T, N, 2), m, or None."""
    @property
    def scenario(self) -> Scenario:
        """The scenario."""
    def to_dict(self) -> dict[str, Any]:
        """The record as in the results file."""
    def to_html(self, path: Union[str, os.PathLike[str]]) -> None:
        """Write the replay page (Simulation records only)."""

@final
class Trials:
    """The trials of one (scenario, controller) cell and their summary."""

    @property
    def reachability(self) -> float:
        """Fraction of successful trials."""
    @property
    def mean_time(self) -> Optional[float]:
        """Mean time to goal of the successes, s."""
    @property
    def formation(self) -> Optional[dict[str, Any]]:
        """Formation means of the row (formation scenarios), else None."""
    @property
    def successes(self) -> int:
        """Successful trials."""
    @property
    def trials(self) -> int:
        """Trials run."""
    @property
    def valid_trials(self) -> int:
        """Valid trials."""
    @property
    def mean_path_length(self) -> float:
        """Mean path length, m."""
    @property
    def mean_collision_points(self) -> float:
        """Mean inferred collision points per trial."""
    @property
    def mean_true_contacts(self) -> float:
        """Mean true contact onsets per trial."""
    @property
    def min_inter_robot_distance(self) -> float:
        """Smallest inter-robot distance, m."""
    @property
    def controller(self) -> str:
        """The controller's name."""
    @property
    def profile(self) -> str:
        """The robot profile's name."""
    @property
    def scenario(self) -> Scenario:
        """The scenario."""
    @property
    def records(self) -> list[Trial]:
        """Every trial, in seed order."""
    def to_dict(self) -> dict[str, Any]:
        """The row as in the command line's results file."""
    def __len__(self) -> int: ...
    def __getitem__(self, key: int, /) -> Trial: ...

def run_trials(
    scenario: _ScenarioLike,
    controller: _ControllerLike,
    *,
    trials: int = 50,
    seed: int = 0,
    profile: str = "ideal",
    record_trajectory: bool = False,
    threads: Optional[int] = None,
    scenario_overrides: Optional[dict[str, Any]] = None,
    profile_overrides: Optional[dict[str, Any]] = None,
) -> Trials:
    """Run trials with the command line's protocol."""

@final
class CommandedSimulation:
    """One trial driven by velocities given each control cycle."""

    def __new__(cls, scenario: _ScenarioLike, *, seed: int = 0, profile: str = "ideal") -> CommandedSimulation: ...
    def step(self, velocities: _ArrayLike) -> bool:
        """One cycle with these (N, 2) effective-centre velocities, m/s; returns done."""
    def observe(self, radius: float, neighbours: int) -> npt.NDArray[np.float32]:
        """Per-robot observations, (N, 11 + 5 K) float32."""
    @property
    def observed_positions(self) -> _FloatArray:
        """Measured body centres, (N, 2), m."""
    @property
    def observed_headings(self) -> _FloatArray:
        """Measured headings, (N,), rad."""
    @property
    def positions(self) -> _FloatArray:
        """True body centres, (N, 2), m."""
    @property
    def goal_distances(self) -> _FloatArray:
        """True body centre to goal point distances, (N,), m."""
    @property
    def in_contact(self) -> npt.NDArray[np.bool_]:
        """Robots that touched an obstacle or wall in the last cycle, (N,)."""
    @property
    def robot_count(self) -> int:
        """Number of robots."""
    @property
    def goal(self) -> tuple[float, float]:
        """The goal point, m."""
    @property
    def goal_radius(self) -> float:
        """The goal radius, m."""
    @property
    def time_limit(self) -> float:
        """The time limit, s."""
    @property
    def period(self) -> float:
        """The control period, s."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def outcome(self) -> str:
        """One of running, success, time_limit, invalid."""
    @property
    def invalid_reason(self) -> Optional[str]:
        """Why the trial is invalid, or None."""
    def record(self) -> Trial:
        """The record so far."""

@final
class Simulation:
    """One trial in the simulator, a control cycle at a time."""

    def __new__(
        cls, scenario: _ScenarioLike, controller: _ControllerLike, *, seed: int = 0, profile: str = "ideal"
    ) -> Simulation: ...
    def step(self) -> bool:
        """Advance one control cycle; returns done."""
    def run(self) -> Trial:
        """Run to the end; returns the record."""
    def record(self) -> Trial:
        """The record so far."""
    @property
    def positions(self) -> _FloatArray:
        """True body centres, (N, 2), m."""
    @property
    def headings(self) -> _FloatArray:
        """True headings, (N,), rad."""
    @property
    def collision_points(self) -> _FloatArray:
        """Inferred collision points, (M, 2), m."""
    @property
    def targets(self) -> Optional[_FloatArray]:
        """Each robot's formation target, (N, 2), m; None for navigation."""
    @property
    def occupancy(self) -> Optional[float]:
        """Fraction of reachable formation targets occupied; None for navigation."""
    @property
    def trajectory(self) -> _FloatArray:
        """Body centres every cycle so far, (T, N, 2), m."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def done(self) -> bool:
        """Whether the trial has ended."""
    @property
    def success(self) -> bool:
        """Whether the success test has passed."""
    @property
    def valid(self) -> bool:
        """False once the trial became invalid."""
    @property
    def seed(self) -> int:
        """The trial seed."""
    @property
    def controller(self) -> str:
        """The controller's name."""
    @property
    def scenario(self) -> Scenario:
        """The scenario."""
