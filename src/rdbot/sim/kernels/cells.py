"""The people's cell list, compiled: bin everyone's centre in square cells, and find who is near a point.

`bin_keys` gives each row of `people` (rows beginning with a disc, `layout.DISC_X`, `DISC_Y`) the
key row * columns + column of its cell, columns clamped to the floor's width; `near` walks the
cells a square of half-side `widen` round (x, y) covers, through the rows sorted by key, and keeps
those whose centre lies within `reach` of (x, y). Both compute a cell as floor(coordinate / cell),
so a centre inside the square is always in a cell the square covers.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.layout import DISC_X, DISC_Y


@numba.njit(cache=True)
def _column(x: float, cell: float, columns: int) -> int:
    return min(columns - 1, max(0, int(math.floor(x / cell))))


@numba.njit(cache=True)
def bin_keys(people: np.ndarray, columns: int, cell: float, keys: np.ndarray) -> None:
    """keys[k] = the cell of row k's centre, as row * columns + column."""
    for k in range(people.shape[0]):
        row = int(math.floor(people[k, DISC_Y] / cell))
        keys[k] = row * columns + _column(people[k, DISC_X], cell, columns)


@numba.njit(cache=True)
def near(people: np.ndarray, order: np.ndarray, keys: np.ndarray, columns: int, cell: float, x: float,
         y: float, reach: float, widen: float, out: np.ndarray) -> int:
    """Write into `out` (sorted) the rows of `people` within `reach` of (x, y), searching the cells of
    the square of half-side `widen` (>= reach); `order` the rows sorted by their `keys` (sorted).
    How many were written."""
    c0, c1 = _column(x - widen, cell, columns), _column(x + widen, cell, columns)
    r0 = max(0, int(math.floor((y - widen) / cell)))
    r1 = int(math.floor((y + widen) / cell))
    found = 0
    for r in range(r0, r1 + 1):
        low = np.searchsorted(keys, r * columns + c0, side="left")
        high = np.searchsorted(keys, r * columns + c1, side="right")
        for i in range(low, high):
            k = order[i]
            if math.hypot(people[k, DISC_X] - x, people[k, DISC_Y] - y) <= reach:
                out[found] = k
                found += 1
    out[:found].sort()
    return found
