"""Exact A* on the coarse grid (SPEC §3): 8 directions, costs 1 and √2, no corner cutting."""

from __future__ import annotations

import math
import operator

import numpy as np
from numba import njit

Cell = tuple[int, int]

SNAP_RADIUS = 5
"""A start or goal inside a wall moves to the nearest free cell at most this many cells away."""

MAX_CELLS = 1 << 24
"""Largest grid accepted: up to here float64 costs order every pair of paths exactly (docs/planner.md)."""

_SQRT2 = math.sqrt(2.0)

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


def astar(blocked: np.ndarray, start: Cell, goal: Cell) -> list[Cell]:
    """An optimal (row, col) cell path from start to goal inclusive, or NoPath saying why.

    A start or goal inside a wall is first moved to the nearest free cell within 5 cells
    (Euclidean distance; ties go to the smaller row, then the smaller column); the path then
    begins or ends at that cell.
    """
    grid = check_grid(blocked)
    start = _free_cell("start", _cell("start", start, grid.shape), grid)
    goal = _free_cell("goal", _cell("goal", goal, grid.shape), grid)
    cols = grid.shape[1]
    path, explored = _search(grid.ravel(), cols, start[0] * cols + start[1], goal[0] * cols + goal[1])
    if path.size == 0:
        raise NoPath(
            f"no path from start {start} to goal {goal}: they are in separate areas "
            f"(the start's area has {explored} free cells and the goal is not among them)"
        )
    rows_, cols_ = np.divmod(path, cols)
    return list(zip(rows_.tolist(), cols_.tolist(), strict=True))


@njit(cache=True, nogil=True)
def _less(a: int, b: int, f: np.ndarray, g: np.ndarray) -> bool:
    """Heap order: smaller f first; on equal f, larger g (deeper nodes, fewer expansions)."""
    return f[a] < f[b] or (f[a] == f[b] and g[a] > g[b])


@njit(cache=True, nogil=True)
def _sift_up(heap, pos, i, f, g):
    node = heap[i]
    while i > 0:
        parent = (i - 1) >> 1
        up = heap[parent]
        if not _less(node, up, f, g):
            break
        heap[i] = up
        pos[up] = i
        i = parent
    heap[i] = node
    pos[node] = i


@njit(cache=True, nogil=True)
def _sift_down(heap, pos, size, f, g):
    i = 0
    node = heap[0]
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and _less(heap[child + 1], heap[child], f, g):
            child += 1
        down = heap[child]
        if not _less(down, node, f, g):
            break
        heap[i] = down
        pos[down] = i
        i = child
    heap[i] = node
    pos[node] = i


@njit(cache=True, nogil=True)
def _search(blocked, cols, start, goal):
    """A* over the flattened grid; returns (path of flat indices, or empty; number of cells closed).

    Each cell's cost g is held exactly as counts (cardinal steps a, diagonal steps b); the float
    keys g = a + b·√2 and f = g + octile are recomputed from those integers, never accumulated.
    """
    n = blocked.size
    rows = n // cols
    sqrt2 = np.sqrt(2.0)
    state = np.zeros(n, np.int8)  # 0 unseen, 1 open, 2 closed
    steps_a = np.empty(n, np.int32)
    steps_b = np.empty(n, np.int32)
    parent = np.empty(n, np.int32)
    f = np.empty(n, np.float64)
    g = np.empty(n, np.float64)
    heap = np.empty(n, np.int32)
    pos = np.empty(n, np.int32)
    goal_r, goal_c = goal // cols, goal % cols

    steps_a[start] = 0
    steps_b[start] = 0
    parent[start] = -1
    dr0, dc0 = abs(start // cols - goal_r), abs(start % cols - goal_c)
    g[start] = 0.0
    f[start] = abs(dr0 - dc0) + min(dr0, dc0) * sqrt2
    heap[0] = start
    pos[start] = 0
    state[start] = 1
    size = 1
    closed = 0
    found = False
    while size > 0:
        u = heap[0]
        size -= 1
        if size > 0:
            heap[0] = heap[size]
            pos[heap[0]] = 0
            _sift_down(heap, pos, size, f, g)
        state[u] = 2
        closed += 1
        if u == goal:
            found = True
            break
        r, c = u // cols, u % cols
        north, south = r > 0 and not blocked[u - cols], r < rows - 1 and not blocked[u + cols]
        west, east = c > 0 and not blocked[u - 1], c < cols - 1 and not blocked[u + 1]
        for k in range(8):
            if k == 0:
                ok, v, diag = north, u - cols, False
            elif k == 1:
                ok, v, diag = south, u + cols, False
            elif k == 2:
                ok, v, diag = west, u - 1, False
            elif k == 3:
                ok, v, diag = east, u + 1, False
            elif k == 4:
                ok, v, diag = north and west, u - cols - 1, True
            elif k == 5:
                ok, v, diag = north and east, u - cols + 1, True
            elif k == 6:
                ok, v, diag = south and west, u + cols - 1, True
            else:
                ok, v, diag = south and east, u + cols + 1, True
            if not ok or blocked[v] or state[v] == 2:
                continue
            a = steps_a[u] + (0 if diag else 1)
            b = steps_b[u] + (1 if diag else 0)
            cost = a + b * sqrt2
            if state[v] == 1:
                if cost >= g[v]:
                    continue
            else:
                state[v] = 1
                pos[v] = size
                heap[size] = v
                size += 1
            steps_a[v] = a
            steps_b[v] = b
            parent[v] = u
            dr, dc = abs(v // cols - goal_r), abs(v % cols - goal_c)
            g[v] = cost
            f[v] = (a + abs(dr - dc)) + (b + min(dr, dc)) * sqrt2
            _sift_up(heap, pos, pos[v], f, g)
    if not found:
        return np.empty(0, np.int32), closed
    length = 1
    node = goal
    while parent[node] != -1:
        node = parent[node]
        length += 1
    path = np.empty(length, np.int32)
    node = goal
    for i in range(length - 1, -1, -1):
        path[i] = node
        node = parent[node]
    return path, closed
