"""A cell list of the people: who may be within reach of a point, without measuring everyone.

    cells = CellList(width_m=20.5, cell_m=2.0)
    cells.rebuild(xy, now, fastest_mps=1.4)   # everyone's centre (rows x, y), binned in square cells
    cells.near(xy, x, y, reach_m, later)       # the rows within reach_m of (x, y) at `later`

Between rebuilds people walk on: `near` widens its search by how far the fastest of them can have
gone since (`fastest_mps` × the time since the rebuild), then measures only the people of the
cells it covers, at their positions now, so it finds exactly the rows within reach. A rebuild
sorts the rows by cell (O(people)); a query costs the cells it covers and the people in them.
"""

from __future__ import annotations

import math

import numpy as np


class CellList:
    """People's centres binned in square cells of `cell_m`, a floor `width_m` wide (x from 0)."""

    def __init__(self, width_m: float, cell_m: float) -> None:
        if not (cell_m > 0 and width_m > 0):
            raise ValueError(f"CellList: width_m and cell_m must be positive metres, got {width_m}, {cell_m}")
        self.cell_m = cell_m
        self._columns = max(1, math.ceil(width_m / cell_m))
        self._order = np.zeros(0, dtype=np.int64)  # rows sorted by cell
        self._keys = np.zeros(0, dtype=np.int64)  # their cells, sorted
        self._built_s = 0.0
        self._fastest = 0.0

    def _cell(self, x: np.ndarray | float, y: np.ndarray | float) -> tuple:
        column = np.clip(np.floor_divide(x, self.cell_m), 0, self._columns - 1).astype(np.int64)
        return column, np.floor_divide(y, self.cell_m).astype(np.int64)

    def rebuild(self, xy: np.ndarray, now: float, fastest_mps: float) -> None:
        """Bin every row of `xy` (columns x, y in m) at time `now`; nobody walks faster than `fastest_mps`."""
        column, row = self._cell(xy[:, 0], xy[:, 1])
        keys = row * self._columns + column
        self._order = np.argsort(keys, kind="stable")
        self._keys = keys[self._order]
        self._built_s, self._fastest = now, fastest_mps

    def near(self, xy: np.ndarray, x: float, y: float, reach_m: float, now: float) -> np.ndarray:
        """The rows of `xy` (positions at `now`, the rows `rebuild` saw) whose centre lies within
        `reach_m` of (x, y), in row order."""
        if not len(self._keys):
            return self._order
        widen = reach_m + self._fastest * max(0.0, now - self._built_s)
        (c0, c1), (r0, r1) = (tuple(int(v) for v in axis)
                              for axis in self._cell(np.array([x - widen, x + widen]),
                                                     np.array([y - widen, y + widen])))
        starts = np.arange(r0, r1 + 1) * self._columns
        low = np.searchsorted(self._keys, starts + c0, side="left")
        high = np.searchsorted(self._keys, starts + c1, side="right")
        rows = np.concatenate([self._order[a:b] for a, b in zip(low.tolist(), high.tolist(), strict=True)])
        if not len(rows):
            return rows
        close = np.hypot(xy[rows, 0] - x, xy[rows, 1] - y) <= reach_m
        return np.sort(rows[close])
