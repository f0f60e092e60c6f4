"""The path planner on the coarse grid (SPEC §3: 8 directions, costs 1 and √2, no corner cutting).

The search is JPS + ALT: Jump Point Search (`jps`) guided by landmark distances (`alt`, built
for a grid asked about twice), an exact, optimal member of the A* family. `astar` is its front
door: it checks the grid and the cells, moves a start or goal out of a wall, keeps the work
arrays and the landmarks, and calls `jps.search`.
"""

from __future__ import annotations

import operator
import threading
from dataclasses import dataclass

import numpy as np

from rdbot.nav import jps
from rdbot.nav.alt import NO_LANDMARKS, GridCache, padded_free

Cell = tuple[int, int]

SNAP_RADIUS = 5
"""A start or goal inside a wall moves to the nearest free cell at most this many cells away."""

MAX_CELLS = 1 << 18
"""Largest grid accepted (262,144 cells, 5x the coarse map's 50,000): up to here the packed heap keys
order every two path costs exactly (docs/planner.md)."""

# Offsets within SNAP_RADIUS, nearest first (Euclidean), ties by smaller row then smaller column.
_SNAP_OFFSETS = sorted(
    ((dr, dc) for dr in range(-SNAP_RADIUS, SNAP_RADIUS + 1) for dc in range(-SNAP_RADIUS, SNAP_RADIUS + 1)
     if 0 < dr * dr + dc * dc <= SNAP_RADIUS * SNAP_RADIUS),
    key=lambda offset: (offset[0] ** 2 + offset[1] ** 2, offset[0], offset[1]),
)


class NoPath(ValueError):
    """No path can be planned; the message says why (outside the map, enclosed, walled in...)."""


def check_grid(blocked: np.ndarray) -> np.ndarray:
    """`blocked` as a C-contiguous 2-D bool array (no copy if it already is one), or a clear ValueError."""
    if not isinstance(blocked, np.ndarray):
        raise ValueError(
            f"blocked must be a 2-D boolean numpy array (True = blocked), got {type(blocked).__name__}"
        )
    if blocked.dtype != np.bool_:
        raise ValueError(
            f"blocked must be a boolean array (True = blocked), got dtype {blocked.dtype}: pass `grid != 0`"
        )
    if blocked.ndim != 2 or blocked.size == 0:
        raise ValueError(f"blocked must be a non-empty 2-D array (rows, cols), got shape {blocked.shape}")
    if blocked.size > MAX_CELLS:
        raise ValueError(f"blocked has {blocked.size} cells, more than the {MAX_CELLS} the planner accepts")
    return np.ascontiguousarray(blocked)


def _cell(name: str, cell: Cell, shape: tuple[int, ...]) -> Cell:
    try:
        row, col = (operator.index(value) for value in cell)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (row, col) pair of integers, got {cell!r}") from None
    rows, cols = shape
    if not (0 <= row < rows and 0 <= col < cols):
        raise NoPath(
            f"{name} ({row}, {col}) is outside the {rows} x {cols} map "
            f"(rows 0..{rows - 1}, cols 0..{cols - 1})"
        )
    return row, col


def _free_cell(name: str, cell: Cell, blocked: np.ndarray) -> Cell:
    """`cell` if free, else the nearest free cell within SNAP_RADIUS (Euclidean; ties: smaller row, col)."""
    row, col = cell
    if not blocked[row, col]:
        return cell
    rows, cols = blocked.shape
    for dr, dc in _SNAP_OFFSETS:
        r, c = row + dr, col + dc
        if 0 <= r < rows and 0 <= c < cols and not blocked[r, c]:
            return r, c
    raise NoPath(
        f"{name} ({row}, {col}) is inside a wall and no free cell lies within {SNAP_RADIUS} cells of it"
    )


def astar(blocked: np.ndarray, start: Cell, goal: Cell, cache: GridCache | None = None) -> list[Cell]:
    """An optimal (row, col) cell path from start to goal inclusive (JPS + ALT), or NoPath saying why.

    A start or goal inside a wall is first moved to the nearest free cell within 5 cells
    (Euclidean distance; ties go to the smaller row, then the smaller column); the path then
    begins or ends at that cell. With a `cache` (the caller's `GridCache`, one per planning
    client), from the second query on the same grid landmark distances (built once, about 50 ms
    of CPU at 50,000 cells) make the search faster; results are the same with or without one.
    """
    cells = astar_cells(blocked, start, goal, cache)
    return list(zip(cells[:, 0].tolist(), cells[:, 1].tolist(), strict=True))


def astar_cells(blocked: np.ndarray, start: Cell, goal: Cell, cache: GridCache | None = None) -> np.ndarray:
    """`astar`'s path as an (n, 2) int64 array of (row, col), for `waypoints.corners` (no list between)."""
    grid = check_grid(blocked)
    start = _free_cell("start", _cell("start", start, grid.shape), grid)
    goal = _free_cell("goal", _cell("goal", goal, grid.shape), grid)
    work = _workspace(grid.shape)
    known = cache.lookup(grid) if cache is not None else None
    if known is None:
        free, landmarks = padded_free(grid, work.free), NO_LANDMARKS
    else:
        free, landmarks = known.free, known.landmarks
    width = grid.shape[1] + 2
    path = jps.search(
        free.ravel(), width, (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1,
        landmarks, work.state, work.steps_a, work.steps_b, work.parent, work.d_row, work.d_col, work.pos,
        work.keys, work.nodes,
    )
    if path.size == 0:
        raise NoPath(
            f"no path from start {start} to goal {goal}: walls separate them on this grid"
        )
    cells = np.empty((path.size, 2), np.int64)
    np.divmod(path, width, out=(cells[:, 0], cells[:, 1]))
    cells -= 1  # the padded grid's border
    return cells


@dataclass(slots=True)
class _Workspace:
    """Work arrays for one grid shape, reused from query to query (one set per thread)."""

    free: np.ndarray  # padded_free(grid) of a grid seen for the first time
    state: np.ndarray
    steps_a: np.ndarray
    steps_b: np.ndarray
    parent: np.ndarray
    d_row: np.ndarray  # the direction each jump point was reached in; (0, 0) at the start
    d_col: np.ndarray
    pos: np.ndarray
    keys: np.ndarray
    nodes: np.ndarray


_WORKSPACES = threading.local()


def _workspace(shape: tuple[int, int]) -> _Workspace:
    work = getattr(_WORKSPACES, "work", None)
    padded = (shape[0] + 2, shape[1] + 2)
    if work is None or work.free.shape != padded:
        n = padded[0] * padded[1]
        work = _Workspace(
            np.zeros(padded, np.bool_), np.empty(n, np.int8), np.empty(n, np.int32), np.empty(n, np.int32),
            np.empty(n, np.int32), np.empty(n, np.int8), np.empty(n, np.int8), np.empty(n, np.int32),
            np.empty(n, np.int64), np.empty(n, np.int32),
        )
        _WORKSPACES.work = work
    return work
