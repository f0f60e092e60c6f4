"""Small synthetic floors for the simulator's tests: straight corridors and a dead end."""

from __future__ import annotations

import numpy as np
import pytest

from rdbot.sim.floor import Floor

MPP = 0.02  # coarse-ish: 2 cm pixels keep these floors small and fast
WALL_M = 0.2


def corridor_walls(width_m: float, length_m: float, closed_end: bool = True) -> np.ndarray:
    """A straight corridor along +x, `width_m` between its walls, walls 20 cm thick all round."""
    wall = round(WALL_M / MPP)
    rows = round(width_m / MPP) + 2 * wall
    cols = round(length_m / MPP) + 2 * wall
    walls = np.zeros((rows, cols), dtype=bool)
    walls[:wall, :] = walls[-wall:, :] = True
    walls[:, :wall] = True
    if closed_end:
        walls[:, -wall:] = True
    return walls


def centre_y(width_m: float) -> float:
    """The corridor's centre line."""
    return WALL_M + width_m / 2


@pytest.fixture(scope="session")
def corridor() -> Floor:
    """20 m long, 1.8 m wide, closed at both ends (its inside spans x 0.2..20.2, y 0.2..2.0)."""
    return Floor(corridor_walls(1.8, 20.0), MPP)


@pytest.fixture(scope="session")
def hall() -> Floor:
    """A 6 m x 6 m empty room."""
    return Floor(corridor_walls(6.0, 6.0), MPP)
