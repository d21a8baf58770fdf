"""Keyword parameters: nested dicts and dotted names merged over the defaults, and errors."""

from typing import Any

import numpy as np
import pytest

import sph_swarm
from conftest import GOAL


def test_params_dict_is_the_serde_form() -> None:
    p = sph_swarm.SphController(2, GOAL).params
    for key in ("period", "v_max", "h", "kappa", "k_p", "k_d", "k_obs", "detector", "memory", "options", "drive"):
        assert key in p, key
    assert set(p["detector"]) >= {"enabled", "threshold", "zeta", "clamp", "gap", "command", "placement"}
    assert set(p["drive"]) == {"offset", "tread", "max_wheel_speed"}
    # f32 values read back as their shortest decimal.
    assert p["period"] == 0.1 and p["h"] == 0.25 and p["detector"]["zeta"] == 0.3
    assert p["options"]["damping"] == "state"


def test_nested_dict_is_merged_over_the_defaults() -> None:
    p = sph_swarm.SphController(2, GOAL, detector={"zeta": 0.2}, drive={"offset": 0.015}).params
    defaults = sph_swarm.default_params("sph-obs")
    assert p["detector"]["zeta"] == pytest.approx(0.2)
    assert p["detector"]["threshold"] == defaults["detector"]["threshold"]
    assert p["drive"]["offset"] == pytest.approx(0.015)
    assert p["drive"]["tread"] == defaults["drive"]["tread"]


def test_dotted_names_work_like_nested_dicts() -> None:
    a = sph_swarm.SphController(2, GOAL, **{"detector.zeta": 0.2, "options.damping": "observed"}).params
    b = sph_swarm.SphController(2, GOAL, detector={"zeta": 0.2}, options={"damping": "observed"}).params
    assert a == b


def test_top_level_enum_and_optional_fields() -> None:
    p = sph_swarm.SphController(
        2, GOAL, h_obs=0.1, search="all-pairs", detector={"placement": {"ahead": {"ahead": 0.02}}, "jam_guard": 0.05}
    ).params
    assert p["h_obs"] == pytest.approx(0.1)
    assert p["search"] == "all-pairs"
    assert p["detector"]["placement"] == {"ahead": {"ahead": 0.02}}
    assert p["detector"]["jam_guard"] == pytest.approx(0.05)
    assert sph_swarm.SphController(2, GOAL, h_obs=None).params.get("h_obs") is None
    # An optional field that is None where the default is not is listed as None, so the
    # dict round-trips (sph-obs-paper has no goal horizon; the project default has one).
    paper = sph_swarm.default_params("sph-obs-paper")
    assert "goal_horizon" in paper and paper["goal_horizon"] is None
    assert sph_swarm.default_params("sph-obs")["goal_horizon"] is not None


def test_params_round_trip_for_every_controller() -> None:
    for name in sph_swarm.controller_names():
        ctrl = sph_swarm.make_controller(name, 2, GOAL)
        assert sph_swarm.make_controller(name, 2, GOAL, **ctrl.params).params == ctrl.params


def test_params_round_trip() -> None:
    ctrl = sph_swarm.SphController(2, GOAL, k_p=2.5, detector={"zeta": 0.25})
    again = sph_swarm.SphController(2, GOAL, **ctrl.params)
    assert again.params == ctrl.params
    plain = sph_swarm.make_controller("sph", 2, GOAL)
    assert sph_swarm.SphController(2, GOAL, obstacle_detection=False, **plain.params).params == plain.params


def test_params_change_the_behaviour() -> None:
    pos = [[0.0, 0.0]]
    slow = sph_swarm.SphController(1, (1.0, 0.0), v_max=0.05).step(pos, [0.0])[0]
    fast = sph_swarm.SphController(1, (1.0, 0.0)).step(pos, [0.0])[0]
    assert np.linalg.norm(slow) == pytest.approx(0.05, rel=1e-5)
    assert np.linalg.norm(fast) == pytest.approx(0.2, rel=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "key", "match"),
    [
        ({"kp": 1.0}, "kp", "unknown field `kp`"),
        ({"detector": {"zetaa": 0.2}}, "detector.zetaa", "unknown field `zetaa`"),
        ({"detector.zetaa": 0.2}, "detector.zetaa", "unknown field `zetaa`"),
        ({"detector": {"zeta": 1.5}}, "detector.zeta", r"in \[0, 1\)"),
        ({"h": -1.0}, "h", "> 0"),
        ({"h": "wide"}, "h", "invalid type"),
        ({"h": float("nan")}, "h", "finite"),
        ({"h": float("inf")}, "h", "finite"),
        ({"k_d": 30.0}, "k_d", "stability"),
        ({"options": {"damping": "heavy"}}, "options.damping", "unknown variant"),
        ({"drive": {"offset": 0.0}}, "drive.offset", "> 0"),
        ({"memory": {"merge_radius": -1.0}}, "memory.merge_radius", "> 0"),
        ({"detector": {"enabled": False}}, "detector.enabled", "obstacle_detection"),
        ({"detector": 3}, "detector", "invalid type"),
        ({"h": object()}, "h", "expected"),
    ],
)
def test_invalid_params_raise_value_error_naming_the_key(kwargs: dict[str, Any], key: str, match: str) -> None:
    with pytest.raises(ValueError, match=match) as e:
        sph_swarm.SphController(2, GOAL, **kwargs)
    assert isinstance(e.value, sph_swarm.ParameterError)
    assert e.value.key == key
    assert key in str(e.value)


@pytest.mark.parametrize(
    ("factory", "kwargs", "key"),
    [
        (lambda **kw: sph_swarm.Bound(2, GOAL, **kw), {"bounce_time": 0.0}, "bounce_time"),
        (lambda **kw: sph_swarm.Bound(2, GOAL, **kw), {"contacts": "bumper"}, "contacts"),
        (lambda **kw: sph_swarm.Rvo(2, GOAL, **kw), {"radius": 0.1}, "radius"),
        (lambda **kw: sph_swarm.make_controller("rvo", 2, GOAL, **kw), {"v_max": -1.0}, "v_max"),
        (lambda **kw: sph_swarm.make_controller("bound", 2, GOAL, **kw), {"detector": {"zeta": 2.0}}, "detector.zeta"),
    ],
)
def test_other_controllers_validate_too(factory: Any, kwargs: dict[str, Any], key: str) -> None:
    with pytest.raises(sph_swarm.ParameterError) as e:
        factory(**kwargs)
    assert e.value.key == key


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True, 2**70])
def test_bad_counts_and_seeds(bad: Any) -> None:
    with pytest.raises(ValueError, match="n_robots"):
        sph_swarm.SphController(bad, GOAL)
    with pytest.raises(ValueError, match="seed"):
        sph_swarm.Bound(2, GOAL, seed=bad)
    with pytest.raises(ValueError, match="seed"):
        sph_swarm.make_controller("bound", 2, GOAL, seed=bad)


def test_large_seed_is_fine() -> None:
    sph_swarm.Bound(2, GOAL, seed=2**64 - 1)


def test_default_params_for_every_name() -> None:
    for name in sph_swarm.controller_names():
        p = sph_swarm.default_params(name)
        assert p["period"] == pytest.approx(0.1) and p["v_max"] == pytest.approx(0.2)
    with pytest.raises(sph_swarm.ParameterError):
        sph_swarm.default_params("nope")


def test_numpy_scalars_are_accepted() -> None:
    ctrl = sph_swarm.make_controller(
        "rvo", np.int64(3), GOAL, seed=np.uint8(4), max_neighbors=np.int32(5), v_max=np.float32(0.1)
    )
    assert ctrl.n_robots == 3
    assert ctrl.params["max_neighbors"] == 5 and ctrl.params["v_max"] == pytest.approx(0.1)
    sph = sph_swarm.SphController(2, GOAL, options={"saturate": np.bool_(False)})
    assert sph.params["options"]["saturate"] is False
    with pytest.raises(sph_swarm.ParameterError, match="n_robots"):
        sph_swarm.SphController(np.float64(2.0), GOAL)
