"""The controllers: construction, step shapes and values, names, goals, masks, contacts."""

import numpy as np
import pytest

import sph_swarm
from conftest import GOAL, lattice


def test_sph_step_shapes_dtypes_and_speed_limit(pos8: np.ndarray) -> None:
    ctrl = sph_swarm.SphController(8, GOAL)
    v, w = ctrl.step(pos8, np.zeros(8))
    assert v.shape == (8, 2) and w.shape == (8, 2)
    assert v.dtype == np.float64 and w.dtype == np.float64
    speed = np.linalg.norm(v, axis=1)
    assert np.all(speed <= ctrl.params["v_max"] + 1e-6)
    # Far from the goal and at rest, every robot starts towards it (+x).
    assert np.all(v[:, 0] > 0)
    # The wheel speeds obey the wheel limit.
    assert np.all(np.abs(w) <= ctrl.params["drive"]["max_wheel_speed"] + 1e-6)


def test_wheel_speeds_reproduce_the_velocity(pos8: np.ndarray) -> None:
    """Eq. 15: forward v = (l + r)/2, turn rate (r - l)/L, velocity of q = v e + w d e_perp."""
    ctrl = sph_swarm.SphController(8, GOAL)
    heading = np.linspace(-2.0, 2.0, 8)
    v, w = ctrl.step(pos8, heading)
    drive = ctrl.params["drive"]
    fwd = (w[:, 0] + w[:, 1]) / 2
    omega = (w[:, 1] - w[:, 0]) / drive["tread"]
    c, s = np.cos(heading), np.sin(heading)
    q_dot = np.column_stack([fwd * c - drive["offset"] * omega * s, fwd * s + drive["offset"] * omega * c])
    np.testing.assert_allclose(q_dot, v, atol=1e-5)


def test_properties(pos8: np.ndarray) -> None:
    ctrl = sph_swarm.SphController(8, GOAL)
    assert ctrl.name == "sph-obs"
    assert ctrl.n_robots == 8
    assert ctrl.period == pytest.approx(0.1)
    assert ctrl.uses_contacts is False
    assert ctrl.collision_points.shape == (0, 2)
    assert ctrl.collision_points.dtype == np.float64
    np.testing.assert_allclose(ctrl.goal, GOAL)
    assert "sph-obs" in repr(ctrl)
    assert isinstance(ctrl, sph_swarm.Controller)


def test_obstacle_detection_off_is_plain_sph() -> None:
    ctrl = sph_swarm.SphController(4, GOAL, obstacle_detection=False)
    assert ctrl.name == "sph"
    assert ctrl.params["detector"]["enabled"] is False


def test_float32_lists_and_strided_inputs_give_the_same_commands(pos8: np.ndarray) -> None:
    heading = np.linspace(-1, 1, 8)
    ref = sph_swarm.SphController(8, GOAL).step(pos8, heading)[0]
    f32 = sph_swarm.SphController(8, GOAL).step(pos8.astype(np.float32), heading.astype(np.float32))[0]
    lists = sph_swarm.SphController(8, GOAL).step(pos8.tolist(), heading.tolist())[0]
    strided_pos = np.asfortranarray(pos8)
    strided_heading = np.repeat(heading, 2)[::2]
    strided = sph_swarm.SphController(8, GOAL).step(strided_pos, strided_heading)[0]
    np.testing.assert_allclose(f32, ref, atol=1e-6)
    np.testing.assert_array_equal(lists, ref)
    np.testing.assert_array_equal(strided, ref)


def test_state_persists_between_steps_and_reset_forgets_it(pos8: np.ndarray) -> None:
    ctrl = sph_swarm.SphController(8, GOAL)
    first = ctrl.step(pos8, np.zeros(8))[0]
    second = ctrl.step(pos8, np.zeros(8))[0]
    assert not np.allclose(first, second)  # the velocity state integrates
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.step(pos8, np.zeros(8))[0], first)


def test_per_robot_goals_and_goal_setter(pos8: np.ndarray) -> None:
    goals = pos8 + np.array([0.0, 0.3])
    ctrl = sph_swarm.SphController(8, goals, obstacle_detection=False, k_rep=0.0, stiffness=0.0, viscosity=0.0)
    assert ctrl.goal.shape == (8, 2)
    v = ctrl.step(pos8, np.zeros(8))[0]
    # Each robot heads for its own goal, straight up (the effective centre is 12.5 mm ahead).
    assert np.all(v[:, 1] > 0)
    ctrl.goal = (0.0, 0.0)
    assert ctrl.goal.shape == (2,)
    with pytest.raises(sph_swarm.InputError, match="goal"):
        ctrl.goal = np.zeros((3, 2))


def test_active_mask_zeroes_inactive_robots(pos8: np.ndarray) -> None:
    ctrl = sph_swarm.SphController(8, GOAL)
    active = np.ones(8, dtype=bool)
    active[3] = False
    v, w = ctrl.step(pos8, np.zeros(8), active=active)
    np.testing.assert_array_equal(v[3], [0.0, 0.0])
    np.testing.assert_array_equal(w[3], [0.0, 0.0])
    assert np.all(np.linalg.norm(np.delete(v, 3, axis=0), axis=1) > 0)
    with pytest.raises(sph_swarm.InputError, match="active"):
        ctrl.step(pos8, np.zeros(8), active=[True] * 7)


def test_zero_robots() -> None:
    ctrl = sph_swarm.SphController(0, GOAL)
    v, w = ctrl.step(np.zeros((0, 2)), np.zeros(0))
    assert v.shape == (0, 2) and w.shape == (0, 2)


@pytest.mark.parametrize(
    ("name", "cls"),
    [
        ("sph-obs", sph_swarm.SphController),
        ("sph-obs-paper", sph_swarm.SphController),
        ("sph", sph_swarm.SphController),
        ("rvo", sph_swarm.Rvo),
        ("bound", sph_swarm.Bound),
    ],
)
def test_make_controller_builds_every_cli_name(name: str, cls: type, pos8: np.ndarray) -> None:
    assert name in sph_swarm.controller_names()
    ctrl = sph_swarm.make_controller(name, 8, GOAL, seed=1)
    assert type(ctrl) is cls
    assert ctrl.name == name
    assert ctrl.params == sph_swarm.default_params(name)
    v, w = ctrl.step(pos8, np.zeros(8))
    assert v.shape == (8, 2) and w.shape == (8, 2)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(w))
    if name != "rvo":  # ORCA first separates robots closer than its radius
        assert np.all(v[:, 0] > 0)


def test_controller_names_are_the_cli_names() -> None:
    assert sph_swarm.controller_names() == ["sph-obs", "sph-obs-paper", "sph", "rvo", "bound"]


def test_make_controller_sph_has_no_detector() -> None:
    assert sph_swarm.make_controller("sph", 2, GOAL).params["detector"]["enabled"] is False
    assert sph_swarm.make_controller("sph-obs", 2, GOAL).params["detector"]["enabled"] is True


def test_make_controller_unknown_name_lists_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="sph-obs, sph-obs-paper, sph, rvo, bound") as e:
        sph_swarm.make_controller("orca", 2, GOAL)
    assert isinstance(e.value, sph_swarm.ParameterError)


def test_make_controller_takes_params() -> None:
    ctrl = sph_swarm.make_controller("rvo", 2, GOAL, v_max=0.1)
    assert ctrl.params["v_max"] == pytest.approx(0.1)
    v = ctrl.step([[0.0, 0.0], [0.0, 0.2]], [0.0, 0.0])[0]
    assert np.all(np.linalg.norm(v, axis=1) <= 0.1 + 1e-6)


def test_rvo_head_on_pair_avoids() -> None:
    ctrl = sph_swarm.Rvo(2, np.array([[0.5, 0.0], [-0.5, 0.0]]))
    for _ in range(3):
        v = ctrl.step([[-0.06, 0.0], [0.06, 0.01]], [0.0, np.pi])[0]
        # Closing at well under the 0.4 m/s a goal seeker would, and turning aside in
        # opposite directions (the upper robot up, the lower one down).
        assert v[0, 0] - v[1, 0] < 0.3
        assert v[0, 1] < -1e-3 < 1e-3 < v[1, 1]


def test_bound_seeks_then_bounces_off_a_contact() -> None:
    ctrl = sph_swarm.Bound(2, (1.0, 0.0), seed=7)
    assert ctrl.uses_contacts is True
    pos = np.array([[0.0, 0.0], [0.0, 0.2]])
    v = ctrl.step(pos, np.zeros(2))[0]
    assert np.all(v[:, 0] > 0)  # seeking the goal at +x
    # Robot 0 touches a wall ahead (normal towards the robot: -x): it bounces back.
    v = ctrl.step(pos, np.zeros(2), contacts=np.array([[0, 0.03, 0.0, -1.0, 0.0]]))[0]
    assert v[0, 0] < 0
    assert v[1, 0] > 0
    assert np.linalg.norm(ctrl.step(pos, np.zeros(2))[0][0]) > 0


def test_bound_seed_is_reproducible_and_matters() -> None:
    def bounce(seed: int) -> np.ndarray:
        ctrl = sph_swarm.Bound(1, (1.0, 0.0), seed=seed)
        ctrl.step([[0.0, 0.0]], [0.0])
        return ctrl.step([[0.0, 0.0]], [0.0], contacts=[[0, 0.03, 0.0, -1.0, 0.0]])[0]

    np.testing.assert_array_equal(bounce(3), bounce(3))
    assert not np.allclose(bounce(3), bounce(4))


def test_bound_contact_errors() -> None:
    ctrl = sph_swarm.Bound(2, (1.0, 0.0))
    pos, h = np.zeros((2, 2)), np.zeros(2)
    ctrl.step(pos, h, contacts=None)
    ctrl.step(pos, h, contacts=np.zeros((0, 5)))
    with pytest.raises(sph_swarm.InputError, match="contacts"):
        ctrl.step(pos, h, contacts=np.zeros((1, 4)))
    with pytest.raises(sph_swarm.InputError, match="robot index"):
        ctrl.step(pos, h, contacts=[[2, 0, 0, 1, 0]])
    with pytest.raises(sph_swarm.InputError, match="robot index"):
        ctrl.step(pos, h, contacts=[[0.5, 0, 0, 1, 0]])
    with pytest.raises(sph_swarm.InputError, match="two contacts"):
        ctrl.step(pos, h, contacts=[[0, 0, 0, 1, 0], [0, 0, 0, 1, 0]])
    with pytest.raises(sph_swarm.InputError, match="not finite"):
        ctrl.step(pos, h, contacts=[[0, np.nan, 0, 1, 0]])


def test_contacts_are_refused_by_controllers_without_a_sensor(pos8: np.ndarray) -> None:
    for ctrl in (sph_swarm.SphController(8, GOAL), sph_swarm.Bound(8, GOAL, contacts="detector")):
        with pytest.raises(sph_swarm.InputError, match="contact sensor"):
            ctrl.step(pos8, np.zeros(8), contacts=[[0, 0, 0, 1, 0]])


def test_detector_infers_a_wall() -> None:
    """A robot that is commanded forward but does not move (pinned at a wall) is detected
    after ceil(I_thr / (1 - zeta)) = 3 cycles; the point is shared and repels the swarm."""
    ctrl = sph_swarm.SphController(1, (1.0, 0.0), obstacle_detection=True)
    pos = np.array([[0.0, 0.0]])
    for _ in range(6):
        ctrl.step(pos, [0.0])
    pts = ctrl.collision_points
    assert pts.shape[0] >= 1 and pts.shape[1] == 2
    # The point is at the robot's effective centre, 12.5 mm ahead of the body centre.
    np.testing.assert_allclose(pts[0], [0.0125, 0.0], atol=1e-6)
    plain = sph_swarm.SphController(1, (1.0, 0.0), obstacle_detection=False)
    for _ in range(6):
        plain.step(pos, [0.0])
    assert plain.collision_points.shape == (0, 2)


def test_many_robots_big_swarm() -> None:
    n = 400
    pos = lattice(n) * 0.5
    v, w = sph_swarm.SphController(n, GOAL).step(pos, np.zeros(n))
    assert v.shape == (n, 2) and np.all(np.isfinite(v)) and np.all(np.isfinite(w))


def test_workspace_is_checked_and_changes_nothing_in_free_space(pos8: np.ndarray) -> None:
    """The workspace only closes the routing field's cells outside it: with no points the
    commands are those without it, to the bit; a bad one is refused by name."""
    a, b = sph_swarm.SphController(8, GOAL), sph_swarm.SphController(8, GOAL)
    for _ in range(3):
        va, _ = a.step(pos8, np.zeros(8))
        vb, _ = b.step(pos8, np.zeros(8), workspace=[-1.0, -1.0, 2.0, 2.0])
    np.testing.assert_array_equal(va, vb)
    with pytest.raises(ValueError, match="workspace.max.x"):
        b.step(pos8, np.zeros(8), workspace=[1.0, 0.0, 0.5, 1.0])
    with pytest.raises(ValueError, match="workspace"):
        b.step(pos8, np.zeros(8), workspace=[0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="workspace"):
        b.step(pos8, np.zeros(8), workspace=[0.0, float("nan"), 1.0, 1.0])
