"""Closed loops driven from Python, and the GIL being released during long calls."""

import threading
import time

import numpy as np

import sph_swarm
from conftest import GOAL, lattice


def unicycle(pos: np.ndarray, heading: np.ndarray, wheels: np.ndarray, dt: float, tread: float):
    """Integrate differential-drive kinematics for one period."""
    forward = (wheels[:, 0] + wheels[:, 1]) / 2
    omega = (wheels[:, 1] - wheels[:, 0]) / tread
    pos = pos + dt * forward[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    return pos, heading + dt * omega


def test_eight_robots_reach_the_goal() -> None:
    n = 8
    ctrl = sph_swarm.SphController(n, GOAL)
    drive = ctrl.params["drive"]
    pos, heading = lattice(n), np.zeros(n)
    start = np.linalg.norm(pos - GOAL, axis=1)
    min_gap = np.inf
    for _ in range(300):  # 30 s
        v, w = ctrl.step(pos, heading)
        pos, heading = unicycle(pos, heading, w, ctrl.period, drive["tread"])
        d = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(n)
        min_gap = min(min_gap, d.min())
    q = pos + drive["offset"] * np.column_stack([np.cos(heading), np.sin(heading)])
    dist = np.linalg.norm(q - GOAL, axis=1)
    assert start.min() > 0.3
    assert dist.max() < 0.12, dist  # the swarm gathers round the goal
    assert np.linalg.norm(v, axis=1).max() < 0.01  # and comes to rest
    assert min_gap > 0.03  # without robots running into each other
    assert ctrl.collision_points.shape == (0, 2)  # free space: nothing inferred


def test_swarm_infers_a_wall_it_cannot_see() -> None:
    """A wall at x = 0.4 that the robots hit but the controller is never told about: collision
    points appear along it, and no robot passes through."""
    n = 8
    ctrl = sph_swarm.SphController(n, GOAL)
    drive = ctrl.params["drive"]
    pos, heading = lattice(n), np.zeros(n)
    wall = 0.4 - 0.0225
    for _ in range(100):
        _, w = ctrl.step(pos, heading)
        pos, heading = unicycle(pos, heading, w, ctrl.period, drive["tread"])
        pos[:, 0] = np.minimum(pos[:, 0], wall)  # the wall stops the body
    pts = ctrl.collision_points
    assert pts.shape[0] >= 1
    assert np.all(np.abs(pts[:, 0] - 0.4) < 0.05)


def test_long_calls_release_the_gil() -> None:
    """While one thread is inside a long step, another thread can take the GIL.

    The main thread sleeps 1 ms at a time and records how late it wakes: to run again after a
    sleep it must retake the GIL, so a step that held the GIL would make it wait for the rest
    of that step (here >= 0.1 s). The main thread sleeps rather than spins, so it does not
    compete with the worker for the (possibly shared) CPU."""
    n = 200_000
    side = int(np.ceil(np.sqrt(n)))
    i = np.arange(n)
    pos = np.column_stack([i % side, i // side]) * 0.1
    ctrl = sph_swarm.SphController(n, GOAL)
    heading = np.zeros(n)
    ctrl.step(pos, heading)  # warm the buffers
    t0 = time.perf_counter()
    ctrl.step(pos, heading)
    one = time.perf_counter() - t0
    done = threading.Event()

    def work() -> None:
        for _ in range(3):
            ctrl.step(pos, heading)
        done.set()

    lateness = []
    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        before = time.perf_counter()
        time.sleep(0.001)
        lateness.append(time.perf_counter() - before - 0.001)
    t.join()
    assert len(lateness) > 3
    assert max(lateness) < 0.5 * one, (max(lateness), one, len(lateness))
