"""Exact A* on the coarse grid (SPEC §3): 8 directions, costs 1 and √2, no corner cutting."""

from __future__ import annotations

import operator
import threading
from dataclasses import dataclass

import numpy as np
from numba import njit

from rdbot.nav import heap
from rdbot.nav.landmarks import NO_LANDMARKS, GridCache, padded_free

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
    """An optimal (row, col) cell path from start to goal inclusive, or NoPath saying why.

    A start or goal inside a wall is first moved to the nearest free cell within 5 cells
    (Euclidean distance; ties go to the smaller row, then the smaller column); the path then
    begins or ends at that cell. With a `cache` (the caller's `GridCache`, one per planning
    client), from the second query on the same grid landmark distances (built once, about 50 ms
    of CPU at 50,000 cells) make the search faster; results are the same with or without one.
    """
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
    path = _search(
        free.ravel(), width, (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1,
        landmarks, work.state, work.steps_a, work.steps_b, work.parent, work.d_row, work.d_col, work.pos,
        work.keys, work.nodes,
    )
    if path.size == 0:
        raise NoPath(
            f"no path from start {start} to goal {goal}: walls separate them on this grid"
        )
    rows, cols = np.divmod(path, width)
    return list(zip((rows - 1).tolist(), (cols - 1).tolist(), strict=True))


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


# The search is Jump Point Search (Harabor & Grastien, in the no-corner-cutting form of their 2014
# paper) over the padded, flattened grid, with costs held exactly as step counts (a straight,
# b diagonal) and the heuristic max(octile, landmark bounds) (docs/planner.md).


@njit(cache=True, nogil=True, inline="always")
def _straight(free, x, step, side, goal):
    """Steps to the next jump point from x along a cardinal `step`, or 0 if a wall comes first."""
    k = 0
    while True:
        x += step
        k += 1
        if not free[x]:
            return 0
        if x == goal:
            return k
        if (free[x - side] and not free[x - step - side]) or (free[x + side] and not free[x - step + side]):
            return k


@njit(cache=True, nogil=True, inline="always")
def _jump(free, x, d_row, d_col, width, goal):
    """Steps to the next jump point from x in direction (d_row, d_col), or 0 if there is none."""
    if d_row == 0:
        return _straight(free, x, d_col, width, goal)
    vertical = d_row * width
    if d_col == 0:
        return _straight(free, x, vertical, 1, goal)
    k = 0
    while free[x + d_col] and free[x + vertical] and free[x + vertical + d_col]:
        x += vertical + d_col
        k += 1
        if x == goal or _straight(free, x, d_col, width, goal) or _straight(free, x, vertical, 1, goal):
            return k
    return 0


@njit(cache=True, nogil=True)
def _successors(free, u, d_row, d_col, width, rows, cols):
    """The directions JPS explores from u reached along (d_row, d_col); returns how many it wrote."""
    if d_row == 0 and d_col == 0:
        count = 0
        for r in (-1, 0, 1):
            for c in (-1, 0, 1):
                if r or c:
                    rows[count], cols[count] = r, c
                    count += 1
        return count
    rows[0], cols[0] = d_row, d_col
    if d_row and d_col:
        rows[1], cols[1], rows[2], cols[2] = d_row, 0, 0, d_col
        return 3
    count = 1
    for side in (-1, 1):
        # A free side cell whose cell behind is blocked is a forced neighbour: go there, and diagonally on.
        s_row, s_col = (0, side) if d_row else (side, 0)
        beside = u + s_row * width + s_col
        if free[beside] and not free[beside - d_row * width - d_col]:
            rows[count], cols[count] = s_row, s_col
            rows[count + 1], cols[count + 1] = s_row + d_row, s_col + d_col
            count += 2
    return count


@njit(cache=True, nogil=True)
def _search(free, width, start, goal, landmarks, state, steps_a, steps_b, parent, d_row, d_col, pos, keys,
            nodes):
    """JPS from start to goal on the padded flat grid: the path as padded indices, empty if none."""
    sqrt2 = np.sqrt(2.0)
    state[:] = 0  # 0 unseen, 1 open, 2 closed
    goal_r, goal_c = goal // width, goal % width
    to_goal = landmarks[goal if landmarks.shape[1] else 0]
    steps_a[start] = 0
    steps_b[start] = 0
    parent[start] = -1
    d_row[start] = 0
    d_col[start] = 0
    state[start] = 1
    size = heap.push(keys, nodes, pos, 0, 0, start)
    todo_r = np.empty(8, np.int64)
    todo_c = np.empty(8, np.int64)
    while size > 0:
        u, size = heap.pop(keys, nodes, pos, size)
        state[u] = 2
        if u == goal:
            return _trace(parent, d_row, d_col, width, goal)
        u_r, u_c = u // width, u % width
        for i in range(_successors(free, u, d_row[u], d_col[u], width, todo_r, todo_c)):
            e_r, e_c = todo_r[i], todo_c[i]
            k = _jump(free, u, e_r, e_c, width, goal)
            if k == 0:
                continue
            v = u + k * (e_r * width + e_c)
            seen = state[v]
            if seen == 2:
                continue
            diagonal = e_r != 0 and e_c != 0
            a = steps_a[u] + (0 if diagonal else k)
            b = steps_b[u] + (k if diagonal else 0)
            g = a + b * sqrt2
            if seen == 1 and g >= steps_a[v] + steps_b[v] * sqrt2:
                continue
            steps_a[v] = a
            steps_b[v] = b
            parent[v] = u
            d_row[v] = e_r
            d_col[v] = e_c
            h_r, h_c = abs(u_r + k * e_r - goal_r), abs(u_c + k * e_c - goal_c)
            h = abs(h_r - h_c) + min(h_r, h_c) * sqrt2
            for j in range(landmarks.shape[1]):
                if to_goal[j] >= 0.0:
                    h = max(h, abs(to_goal[j] - landmarks[v, j]))
            key = heap.cost_key(g + h, g)
            if seen == 1:
                heap.decrease(keys, nodes, pos, key, v)
            else:
                state[v] = 1
                size = heap.push(keys, nodes, pos, size, key, v)
    return np.empty(0, np.int64)


@njit(cache=True, nogil=True)
def _trace(parent, d_row, d_col, width, goal):
    """Every cell from the start to `goal`, filling in the straight runs between jump points."""
    length = 1
    node = goal
    while parent[node] != -1:
        length += max(abs(node // width - parent[node] // width), abs(node % width - parent[node] % width))
        node = parent[node]
    path = np.empty(length, np.int64)
    node = goal
    i = length - 1
    path[i] = node
    while parent[node] != -1:
        back = -(d_row[node] * width + d_col[node])
        target = parent[node]
        while node != target:
            node += back
            i -= 1
            path[i] = node
    return path
