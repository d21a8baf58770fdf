"""Orca: RVO2's simulator API and results."""

import numpy as np
import pytest

import sph_swarm


def make() -> sph_swarm.Orca:
    # RVO2's examples: time step 0.25 s, neighbour distance 15, 10 neighbours, horizons 10 s,
    # radius 1.5, maximum speed 2.
    return sph_swarm.Orca(0.25, 15.0, 10, 10.0, 10.0, 1.5, 2.0)


def test_head_on_pair_takes_half_the_avoidance_each() -> None:
    sim = make()
    assert sim.add_agents([[-5.0, 0.0], [5.0, 0.0]]) == [0, 1]
    sim.set_pref_velocities([[1.0, 0.0], [-1.0, 0.0]])
    sim.step()
    # The sph-core doctest value: each may approach at 0.35 m/s only.
    np.testing.assert_allclose(sim.velocities, [[0.35, 0.0], [-0.35, 0.0]], atol=1e-5)
    np.testing.assert_allclose(sim.positions, [[-5.0 + 0.35 * 0.25, 0.0], [5.0 - 0.35 * 0.25, 0.0]], atol=1e-5)
    assert sim.global_time == pytest.approx(0.25)
    assert sim.time_step == pytest.approx(0.25)
    assert sim.num_agents == len(sim) == 2
    assert sim.positions.dtype == np.float64 and sim.positions.shape == (2, 2)
    np.testing.assert_allclose(sim.pref_velocities, [[1.0, 0.0], [-1.0, 0.0]])


def test_initial_velocities_and_ids_continue() -> None:
    sim = make()
    sim.add_agents([[0.0, 0.0]])
    assert sim.add_agents(np.array([[10.0, 0.0], [20.0, 0.0]]), velocities=[[1.0, 0.0], [0.0, 1.0]]) == [1, 2]
    np.testing.assert_allclose(sim.velocities, [[0, 0], [1, 0], [0, 1]])


def test_obstacle_blocks_the_way() -> None:
    """An agent driving at a square (counter-clockwise vertices) stops short of it."""
    sim = make()
    sim.add_agents([[-10.0, 0.0]])
    first = sim.add_obstacle([[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]])
    assert first == 0
    sim.process_obstacles()
    for _ in range(100):
        sim.set_pref_velocities([[2.0, 0.0]])
        sim.step()
        # The disc of radius 1.5 never enters the square.
        assert sim.positions[0, 0] < -2.0 - 1.5 + 1e-3
    assert sim.positions[0, 0] > -5.0  # it did drive up to it


def test_unobstructed_agent_moves_at_its_preferred_velocity() -> None:
    sim = make()
    sim.add_agents([[0.0, 0.0]])
    sim.add_obstacle([[100.0, 100.0], [101.0, 100.0]])  # far away, a two-sided segment
    for _ in range(4):
        sim.set_pref_velocities([[1.0, 0.5]])
        sim.step()
    np.testing.assert_allclose(sim.positions, [[1.0, 0.5]], atol=1e-5)


def test_orca_errors() -> None:
    with pytest.raises(sph_swarm.ParameterError, match="time_step"):
        sph_swarm.Orca(0.0, 15.0, 10, 10.0, 10.0, 1.5, 2.0)
    with pytest.raises(sph_swarm.ParameterError, match="radius"):
        sph_swarm.Orca(0.25, 15.0, 10, 10.0, 10.0, -1.5, 2.0)
    with pytest.raises(sph_swarm.ParameterError, match="time_horizon"):
        sph_swarm.Orca(0.25, 15.0, 10, 0.0, 10.0, 1.5, 2.0)
    with pytest.raises(sph_swarm.ParameterError, match="max_neighbors"):
        sph_swarm.Orca(0.25, 15.0, -1, 10.0, 10.0, 1.5, 2.0)
    with pytest.raises(sph_swarm.ParameterError, match="max_speed"):
        sph_swarm.Orca(0.25, 15.0, 10, 10.0, 10.0, 1.5, float("nan"))
    sim = make()
    sim.add_agents([[0.0, 0.0], [5.0, 0.0]])
    with pytest.raises(sph_swarm.InputError, match="`velocities` has 1 rows, expected 2"):
        sim.set_pref_velocities([[1.0, 0.0]])
    with pytest.raises(sph_swarm.InputError, match="`vertices` has 1 rows"):
        sim.add_obstacle([[0.0, 0.0]])
    with pytest.raises(sph_swarm.InputError, match="`vertices` row 1 is not finite"):
        sim.add_obstacle([[0.0, 0.0], [np.nan, 1.0]])
    with pytest.raises(sph_swarm.InputError, match="`positions`"):
        sim.add_agents(np.zeros((2, 3)))
    with pytest.raises(sph_swarm.InputError, match="`velocities` has 1 rows, expected 2"):
        sim.add_agents(np.zeros((2, 2)), velocities=np.zeros((1, 2)))
    assert sim.num_agents == 2  # failed calls add nothing
