"""Property tests (hypothesis) of the Python -> Rust conversions: whatever a user passes as
a parameter or an array, the call either succeeds or raises the module's own error; it never
crashes, hangs or raises anything else."""

from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import sph_swarm
from conftest import GOAL

# JSON-like values, nested up to a few levels, with the awkward scalars a user may pass.
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=20,
)


@settings(max_examples=200, deadline=None)
@given(key=st.sampled_from(["detector", "memory", "options", "drive", "h", "kappa", "v_max"]), value=values)
def test_any_parameter_value_is_accepted_or_a_parameter_error(key: str, value: Any) -> None:
    try:
        sph_swarm.SphController(4, GOAL, **{key: value})
    except sph_swarm.ParameterError:
        pass


@settings(max_examples=50, deadline=None)
@given(depth=st.integers(min_value=33, max_value=3000))
def test_nesting_past_the_limit_is_always_refused(depth: int) -> None:
    v: Any = 0.1
    for _ in range(depth):
        v = {"zeta": v}
    try:
        sph_swarm.SphController(4, GOAL, detector=v)
    except sph_swarm.ParameterError as e:
        assert "nested deeper" in str(e)
    else:
        raise AssertionError(f"depth {depth} accepted")


@settings(max_examples=200, deadline=None)
@given(
    rows=st.lists(
        st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=3),
        max_size=5,
    )
)
def test_any_array_is_accepted_or_an_input_error(rows: list[list[float]]) -> None:
    sim = sph_swarm.Orca(0.25, 15.0, 10, 10.0, 10.0, 1.5, 2.0)
    try:
        ids = sim.add_agents(rows)
    except (sph_swarm.InputError, ValueError):
        return
    a = np.asarray(rows, dtype=np.float64)
    assert a.ndim == 2 and a.shape[1] == 2 and np.isfinite(a).all() and len(ids) == len(rows)
