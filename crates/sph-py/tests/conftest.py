"""Shared fixtures of the sph_swarm tests."""

import numpy as np
import pytest

GOAL = (0.75, 0.45)


def lattice(n: int) -> np.ndarray:
    """n body centres in rows of four, 40 mm by 50 mm apart, left of the goal."""
    i = np.arange(n)
    return np.column_stack([0.1 + 0.04 * (i % 4), 0.40 + 0.05 * (i // 4)]).astype(np.float64)


@pytest.fixture
def pos8() -> np.ndarray:
    return lattice(8)
