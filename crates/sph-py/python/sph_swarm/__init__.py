"""sph_swarm: SPH swarm control for obstacle-unaware navigation, from Python.

The controllers of Eguchi et al., "Robot Swarm Control Based on Smoothed Particle
Hydrodynamics for Obstacle-Unaware Navigation" (IROS 2024), their baselines, RVO2's ORCA
simulator and the project's Rapier2d simulator, as a thin layer over the Rust crates.

- Controllers: SphController, Bound, Rvo, make_controller (any name in controller_names()),
  default_params. One call of .step(positions, headings) is one control cycle.
- ORCA: Orca, with RVO2's simulator API.
- Simulator: load_scenario (scenario_names() lists the built-ins), Simulation (one trial, a
  control cycle at a time), CommandedSimulation (one trial driven by velocities from Python:
  the step API of the reinforcement-learning environments in sph_swarm.envs), run_trials (a batch with the command line's protocol and results).
- Plots: sph_swarm.plot.trajectories (the paper's Fig. 4; needs matplotlib).

Arrays are numpy float64 (float32 and nested lists accepted on input): positions and
velocities (N, 2) in m and m/s, headings (N,) in rad. Every error derives from SphSwarmError;
bad parameters raise ParameterError and bad arrays InputError, both also ValueError;
ScenarioError names the scenario file and key.
"""

from sph_swarm._sph_swarm import (
    ROBOT_RADIUS,
    Bound,
    CommandedSimulation,
    Controller,
    InputError,
    Orca,
    ParameterError,
    Rvo,
    Scenario,
    ScenarioError,
    Simulation,
    SimulationError,
    SphController,
    SphSwarmError,
    Trial,
    Trials,
    __version__,
    controller_names,
    default_params,
    load_scenario,
    make_controller,
    run_trials,
    scenario_names,
)

from sph_swarm import plot  # noqa: E402  (matplotlib itself is imported only when drawing)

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
    "plot",
    "scenario_names",
]
