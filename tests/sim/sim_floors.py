"""Small synthetic floors for the simulator's tests: straight corridors, closed or open at the end."""

from __future__ import annotations

import numpy as np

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
