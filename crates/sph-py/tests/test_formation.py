"""Formation scenarios from Python: per-robot targets, occupancy and the formation metrics."""

import numpy as np
import sph_swarm


def test_simulation_exposes_targets_and_occupancy():
    sim = sph_swarm.Simulation("formation_ring_pillar", "rvo-assign", seed=1)
    targets = sim.targets
    assert targets is not None and targets.shape == (20, 2)
    # One distinct target per robot, on the ring of radius 0.2 m around (0.6, 0.45) (a 24-gon:
    # its chords come within 0.2 (1 - cos(pi/24)) = 1.7 mm of the centre's circle).
    radii = np.hypot(targets[:, 0] - 0.6, targets[:, 1] - 0.45)
    assert np.all((radii <= 0.2 + 1e-6) & (radii >= 0.2 * np.cos(np.pi / 24) - 1e-6))
    assert len({tuple(t) for t in np.round(targets, 6)}) == 20
    assert sim.occupancy == 0.0
    for _ in range(50):
        sim.step()
    assert 0.0 <= sim.occupancy <= 1.0
    rec = sim.record()
    f = rec.formation
    assert f is not None and f["unreachable_targets"] == 0
    assert set(f) >= {"occupancy", "t90_s", "matched_error_mean_m", "hausdorff_m", "stuck_robots"}


def test_navigation_has_no_formation():
    sim = sph_swarm.Simulation("barricade", "sph-obs", seed=0)
    assert sim.targets is None and sim.occupancy is None
    sim.step()
    assert sim.record().formation is None


def test_run_trials_rows_carry_the_formation_means():
    rows = sph_swarm.run_trials("formation_square_blocked", "sph-obs", trials=2)
    f = rows.formation
    assert f is not None
    assert f["unreachable_targets"] > 0
    assert 0.0 <= f["mean_occupancy"] <= 1.0
    d = rows.to_dict()
    assert d["mean_occupancy"] == f["mean_occupancy"]
    assert all(r.formation is not None for r in rows.records)


def test_blocked_targets_are_recorded_and_handed_to_the_controller():
    # The box square's five targets inside the box: sph-obs's contacts show them blocked, and
    # the assignment moves them (docs/formation.md, "Blocked targets"). Seed 9 moves all five
    # (in others some robots given box targets are routed round the box and never held there).
    sim = sph_swarm.Simulation("formation_square_blocked", "sph-obs", seed=9)
    rec = sim.run()
    moved = rec.formation["relocated_targets"]
    assert len(moved) == 5
    assert {tuple(m) for m in map(dict.keys, moved)} == {("target", "from", "to", "cycle")}
    # Every move left the box (x 0.75-0.85, y 0.26-0.62) for a place some robot has been.
    for m in moved:
        x, y = m["to"]
        assert not (0.75 - 0.0225 < x < 0.85 + 0.0225 and 0.26 - 0.0225 < y < 0.62 + 0.0225), m
        assert 0.75 <= m["from"][0] <= 0.85, m
    # The targets handed to the controller now are the moved ones.
    now = {tuple(np.round(t, 5)) for t in sim.targets}
    assert all(tuple(np.round(m["to"], 5)) in now for m in moved)
