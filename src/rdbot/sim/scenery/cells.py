"""A cell list of the people: who may be within reach of a point, without measuring everyone.

    cells = CellList(width_m=20.5, cell_m=2.0)
    cells.rebuild(walkers, now, fastest_mps=1.4)   # everyone's centre binned in square cells
    cells.near(walkers, x, y, reach_m, later)      # the rows within reach_m of (x, y) at `later`

Rows begin with a disc (`kernels.layout.DISC_X`, `DISC_Y`: the walkers array as it is). Between
rebuilds people walk on: `near` widens its search by how far the fastest of them can have gone
since (`fastest_mps` × the time since the rebuild), then measures only the people of the cells it
covers, at their positions now, so it finds exactly the rows within reach. A rebuild sorts the
rows by cell (O(people)); a query costs the cells it covers and the people in them
(`kernels.cells`).
"""

from __future__ import annotations

import math

import numpy as np

from rdbot.sim.kernels import cells


class CellList:
    """People's centres binned in square cells of `cell_m`, a floor `width_m` wide (x from 0)."""

    def __init__(self, width_m: float, cell_m: float) -> None:
        if not (cell_m > 0 and width_m > 0):
            raise ValueError(f"CellList: width_m and cell_m must be positive metres, got {width_m}, {cell_m}")
        self.cell_m = cell_m
        self._columns = max(1, math.ceil(width_m / cell_m))
        self._order = np.zeros(0, dtype=np.int64)  # rows sorted by cell
        self._keys = np.zeros(0, dtype=np.int64)  # their cells, sorted
        self._found = np.zeros(0, dtype=np.int64)  # room for every row, for `near`
        self._built_s = 0.0
        self._fastest = 0.0

    def rebuild(self, people: np.ndarray, now: float, fastest_mps: float) -> None:
        """Bin every row of `people` at time `now`; nobody walks faster than `fastest_mps`."""
        keys = np.empty(people.shape[0], dtype=np.int64)
        cells.bin_keys(people, self._columns, self.cell_m, keys)
        self._order = np.argsort(keys, kind="stable")
        self._keys = keys[self._order]
        if len(self._found) != len(keys):
            self._found = np.empty(len(keys), dtype=np.int64)
        self._built_s, self._fastest = now, fastest_mps

    def near(self, people: np.ndarray, x: float, y: float, reach_m: float, now: float) -> np.ndarray:
        """The rows of `people` (positions at `now`, the rows `rebuild` saw) whose centre lies within
        `reach_m` of (x, y), in row order."""
        widen = reach_m + self._fastest * max(0.0, now - self._built_s)
        found = cells.near(people, self._order, self._keys, self._columns, self.cell_m, x, y, reach_m, widen,
                           self._found)
        return self._found[:found].copy()
