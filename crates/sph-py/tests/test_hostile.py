"""Hostile but fair calls: each raises a clear error instead of crashing the interpreter,
allocating without bound, or silently doing something else."""

from typing import Any

import numpy as np
import pytest

import sph_swarm
from conftest import GOAL


def test_a_self_referential_parameter_raises() -> None:
    d: dict[str, Any] = {}
    d["a"] = d
    with pytest.raises(sph_swarm.ParameterError, match="nested deeper"):
        sph_swarm.SphController(8, GOAL, detector=d)
    lst: list[Any] = []
    lst.append(lst)
    with pytest.raises(sph_swarm.ParameterError, match="nested deeper"):
        sph_swarm.SphController(8, GOAL, detector={"placement": lst})


def test_a_deeply_nested_parameter_raises() -> None:
    deep: dict[str, Any] = {}
    cur = deep
    for _ in range(15_000):
        cur["x"] = {}
        cur = cur["x"]
    with pytest.raises(sph_swarm.ParameterError, match="nested deeper"):
        sph_swarm.SphController(8, GOAL, detector=deep)


@pytest.mark.parametrize("n", [10**8, 10**12, 2**64])
def test_too_many_robots_raise_before_allocating(n: int) -> None:
    with pytest.raises(sph_swarm.ParameterError, match="n_robots"):
        sph_swarm.SphController(n, GOAL)


def test_a_clockwise_obstacle_is_refused_and_a_bounding_one_accepted() -> None:
    sim = sph_swarm.Orca(
        time_step=0.25,
        neighbor_dist=15.0,
        max_neighbors=10,
        time_horizon=5.0,
        time_horizon_obst=5.0,
        radius=1.0,
        max_speed=2.0,
    )
    square = [[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]]
    with pytest.raises(sph_swarm.ParameterError, match="counter-clockwise"):
        sim.add_obstacle(square[::-1])
    assert sim.add_obstacle(square) == 0
    walls = [[-20.0, -20.0], [-20.0, 20.0], [20.0, 20.0], [20.0, -20.0]]
    assert sim.add_bounding_obstacle(walls) == 4
    with pytest.raises(sph_swarm.ParameterError, match="clockwise"):
        sim.add_bounding_obstacle(walls[::-1])


def test_simulation_refuses_a_controller_built_for_another_goal() -> None:
    scenario = sph_swarm.load_scenario("entry")
    goal = scenario.goal
    n = scenario.n_robots
    with pytest.raises(sph_swarm.ParameterError, match="goal"):
        sph_swarm.Simulation(scenario, sph_swarm.SphController(n, (0.1, 0.1)))
    sim = sph_swarm.Simulation(scenario, sph_swarm.SphController(n, (float(goal[0]), float(goal[1]))))
    assert np.isfinite(sim.positions).all()
