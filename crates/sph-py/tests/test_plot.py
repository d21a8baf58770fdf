"""sph_swarm.plot: the Fig. 4 picture."""

import pathlib

import numpy as np
import pytest

import sph_swarm

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from matplotlib.collections import PathCollection  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402

import sph_swarm.plot  # noqa: E402


def test_trajectories_draws_fig4(tmp_path: pathlib.Path) -> None:
    import matplotlib.pyplot as plt

    sim = sph_swarm.Simulation("dense_pillar", "sph-obs", seed=3)
    trial = sim.run()
    ax = sph_swarm.plot.trajectories(trial)
    n = sim.scenario.n_robots
    lines = ax.get_lines()
    assert len(lines) == n
    assert all(line.get_color() == "blue" for line in lines)
    np.testing.assert_allclose(lines[0].get_xydata(), trial.trajectory[:, 0, :])
    polys = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(polys) == len(sim.scenario.obstacles)
    assert all(p.get_facecolor()[:3] == to_rgba("black")[:3] for p in polys)
    red = [p for p in ax.patches if isinstance(p, Circle) and p.get_facecolor()[:3] == to_rgba("red")[:3]]
    assert len(red) == n
    lime = [p for p in ax.patches if p.get_facecolor()[:3] == to_rgba("lime")[:3]]
    assert len(lime) == 2 and any(isinstance(p, Rectangle) for p in lime)
    scat = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert len(scat) == 1 and scat[0].get_offsets().shape[0] == trial.collision_points.shape[0]
    assert tuple(scat[0].get_facecolor()[0][:3]) == to_rgba("magenta")[:3]
    out = tmp_path / "fig4.png"
    ax.figure.savefig(out)
    assert out.stat().st_size > 1000
    plt.close(ax.figure)


def test_trajectories_into_given_axes_and_from_a_simulation() -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    sim = sph_swarm.Simulation("entry", "sph-obs", seed=0)
    for _ in range(5):
        sim.step()
    assert sph_swarm.plot.trajectories(sim, ax=ax) is ax
    assert ax.get_lines()[0].get_xydata().shape == (6, 2)
    plt.close(fig)


def test_trajectories_needs_a_trajectory() -> None:
    rec = sph_swarm.run_trials("entry", "sph-obs", trials=1)[0]
    with pytest.raises(ValueError, match="record_trajectory"):
        sph_swarm.plot.trajectories(rec)
    with pytest.raises(TypeError):
        sph_swarm.plot.trajectories("entry")  # type: ignore[arg-type]
