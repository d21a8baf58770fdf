"""Array arguments: every wrong shape, dtype, length or non-finite value raises InputError
(a ValueError) naming the argument."""

from typing import Any

import numpy as np
import pytest

import sph_swarm
from conftest import GOAL


@pytest.fixture
def ctrl() -> sph_swarm.SphController:
    return sph_swarm.SphController(8, GOAL)


POS = np.zeros((8, 2))
HEAD = np.zeros(8)


@pytest.mark.parametrize(
    ("positions", "headings", "arg", "match"),
    [
        (np.zeros((7, 2)), HEAD, "positions", "7 rows, expected 8"),
        (np.zeros((8, 3)), HEAD, "positions", r"shape \(8, 2\)"),
        (np.zeros(16), HEAD, "positions", r"shape \(8, 2\), got \(16,\)"),
        (np.zeros((8, 2), dtype=np.int64), HEAD, "positions", "dtype int64"),
        (np.zeros((8, 2), dtype=complex), HEAD, "positions", "dtype complex128"),
        (np.full((8, 2), np.nan), HEAD, "positions", "row 0 is not finite"),
        (np.where(np.arange(16).reshape(8, 2) == 9, np.inf, 0.0), HEAD, "positions", "row 4 is not finite"),
        (np.full((8, 2), 1e300), HEAD, "positions", "float32 range"),
        ("abc", HEAD, "positions", "cannot be converted"),
        ([[0.0, 0.0]] * 7 + [[0.0]], HEAD, "positions", "cannot be converted"),
        (POS, np.zeros(7), "headings", "7 entries, expected 8"),
        (POS, np.zeros((8, 1)), "headings", r"shape \(8,\)"),
        (POS, np.zeros(8, dtype=np.int32), "headings", "dtype int32"),
        (POS, np.r_[np.zeros(7), np.nan], "headings", r"`headings`\[7\] is not finite"),
    ],
)
def test_step_input_errors(
    ctrl: sph_swarm.SphController, positions: Any, headings: Any, arg: str, match: str
) -> None:
    with pytest.raises(ValueError, match=match) as e:
        ctrl.step(positions, headings)
    assert isinstance(e.value, sph_swarm.InputError)
    assert f"`{arg}`" in str(e.value)


def test_a_failed_step_leaves_the_state_unchanged(ctrl: sph_swarm.SphController) -> None:
    pos = np.column_stack([np.linspace(0, 0.3, 8), np.zeros(8)])
    fresh = sph_swarm.SphController(8, GOAL)
    with pytest.raises(sph_swarm.InputError):
        ctrl.step(np.full((8, 2), np.nan), HEAD)
    np.testing.assert_array_equal(ctrl.step(pos, HEAD)[0], fresh.step(pos, HEAD)[0])


@pytest.mark.parametrize(
    ("goal", "match"),
    [
        ((0.0, np.nan), "not finite"),
        ((0.0, 1.0, 2.0), r"shape \(2,\) or \(8, 2\)"),
        (np.zeros((7, 2)), "7 rows, expected 8"),
        (np.zeros(2, dtype=np.int64), "dtype int64"),
        ("here", "cannot be converted"),
    ],
)
def test_goal_errors(goal: Any, match: str) -> None:
    with pytest.raises(sph_swarm.InputError, match=match) as e:
        sph_swarm.SphController(8, goal)
    assert "`goal`" in str(e.value)


def test_goal_accepts_ints_in_a_list() -> None:
    np.testing.assert_array_equal(sph_swarm.SphController(2, [1, 0]).goal, [1.0, 0.0])
