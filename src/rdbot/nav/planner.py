"""Exact A* on the coarse grid (SPEC §3): 8 directions, costs 1 and √2, no corner cutting."""

from __future__ import annotations

import operator
import threading
from dataclasses import dataclass

import numpy as np
from numba import njit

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


def astar(blocked: np.ndarray, start: Cell, goal: Cell) -> list[Cell]:
    """An optimal (row, col) cell path from start to goal inclusive, or NoPath saying why.

    A start or goal inside a wall is first moved to the nearest free cell within 5 cells
    (Euclidean distance; ties go to the smaller row, then the smaller column); the path then
    begins or ends at that cell.
    """
    grid = check_grid(blocked)
    start = _free_cell("start", _cell("start", start, grid.shape), grid)
    goal = _free_cell("goal", _cell("goal", goal, grid.shape), grid)
    work = _workspace(grid.shape)
    np.logical_not(grid, out=work.free[1:-1, 1:-1])
    width = grid.shape[1] + 2
    path, closed = _search(
        work.free.ravel(), width, (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1,
        work.state, work.steps_a, work.steps_b, work.parent, work.direction, work.pos, work.keys, work.nodes,
    )
    if path.size == 0:
        raise NoPath(
            f"no path from start {start} to goal {goal}: they are in separate areas "
            f"(the search closed {closed} cells around the start without meeting the goal)"
        )
    rows, cols = np.divmod(path, width)
    return list(zip((rows - 1).tolist(), (cols - 1).tolist(), strict=True))


@dataclass(slots=True)
class _Workspace:
    """Work arrays for one grid shape, reused from query to query (one set per thread)."""

    free: np.ndarray  # the grid inverted, with a blocked border one cell wide
    state: np.ndarray
    steps_a: np.ndarray
    steps_b: np.ndarray
    parent: np.ndarray
    direction: np.ndarray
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
            np.empty(n, np.int32), np.empty(n, np.int8), np.empty(n, np.int32), np.empty(n, np.int64),
            np.empty(n, np.int32),
        )
        _WORKSPACES.work = work
    return work


# The search is Jump Point Search (Harabor & Grastien, in the no-corner-cutting form of their 2014
# paper) over the padded, flattened grid. Costs are held exactly as step counts (a cardinal, b
# diagonal); heap keys pack floor(f * 2**23) above a 20-bit tie-break that prefers larger g
# (docs/planner.md proves the packing orders every two distinct f values correctly).
_KEY_SCALE = float(1 << 23)
_TIE_BITS = 20
_TIE_MAX = (1 << _TIE_BITS) - 1
# Directions 0..7 as (d_row, d_col); 8 marks the start (no parent direction).
_D_ROW = np.array([-1, 1, 0, 0, -1, -1, 1, 1], np.int64)
_D_COL = np.array([0, 0, -1, 1, -1, 1, -1, 1], np.int64)
_START = 8


@njit(cache=True, nogil=True, inline="always")
def _key(f_a, f_b, g):
    tie = min(np.int64(g), _TIE_MAX)
    return (np.int64((f_a + f_b * np.sqrt(2.0)) * _KEY_SCALE) << _TIE_BITS) | (_TIE_MAX - tie)


@njit(cache=True, nogil=True, inline="always")
def _sift_up(keys, nodes, pos, i, key, node):
    while i > 0:
        up = (i - 1) >> 1
        if keys[up] <= key:
            break
        keys[i] = keys[up]
        nodes[i] = nodes[up]
        pos[nodes[i]] = i
        i = up
    keys[i] = key
    nodes[i] = node
    pos[node] = i


@njit(cache=True, nogil=True, inline="always")
def _sift_down(keys, nodes, pos, size, key, node):
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if key <= keys[child]:
            break
        keys[i] = keys[child]
        nodes[i] = nodes[child]
        pos[nodes[i]] = i
        i = child
    keys[i] = key
    nodes[i] = node
    pos[node] = i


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
def _diagonal(free, x, d_row, d_col, width, goal):
    """Steps to the next jump point from x along a diagonal, or 0 if the way closes first."""
    vertical = d_row * width
    k = 0
    while free[x + d_col] and free[x + vertical] and free[x + vertical + d_col]:
        x += vertical + d_col
        k += 1
        if x == goal or _straight(free, x, d_col, width, goal) or _straight(free, x, vertical, 1, goal):
            return k
    return 0


@njit(cache=True, nogil=True, inline="always")
def _jump(free, x, direction, width, goal):
    d_row, d_col = _D_ROW[direction], _D_COL[direction]
    if direction >= 4:
        return _diagonal(free, x, d_row, d_col, width, goal)
    if d_row:
        return _straight(free, x, d_row * width, 1, goal)
    return _straight(free, x, d_col, width, goal)


@njit(cache=True, nogil=True, inline="always")
def _direction(d_row, d_col):
    for direction in range(8):
        if _D_ROW[direction] == d_row and _D_COL[direction] == d_col:
            return direction
    return _START


@njit(cache=True, nogil=True)
def _successors(free, u, came, width, out):
    """The directions JPS explores from u reached along `came`; returns how many it wrote to `out`."""
    if came == _START:
        for direction in range(8):
            out[direction] = direction
        return 8
    d_row, d_col = _D_ROW[came], _D_COL[came]
    out[0] = came
    if came >= 4:
        out[1] = _direction(d_row, 0)
        out[2] = _direction(0, d_col)
        return 3
    count = 1
    for side in (-1, 1):
        # A free side cell whose cell behind is blocked is a forced neighbour: go there, and diagonally on.
        s_row, s_col = (0, side) if d_row else (side, 0)
        beside = u + s_row * width + s_col
        if free[beside] and not free[beside - d_row * width - d_col]:
            out[count] = _direction(s_row, s_col)
            out[count + 1] = _direction(s_row + d_row, s_col + d_col)
            count += 2
    return count


@njit(cache=True, nogil=True)
def _search(free, width, start, goal, state, steps_a, steps_b, parent, direction, pos, keys, nodes):
    """JPS from start to goal on the padded flat grid: (path of padded indices or empty, cells closed)."""
    sqrt2 = np.sqrt(2.0)
    state[:] = 0  # 0 unseen, 1 open, 2 closed
    goal_r, goal_c = goal // width, goal % width
    steps_a[start] = 0
    steps_b[start] = 0
    parent[start] = -1
    direction[start] = _START
    state[start] = 1
    keys[0] = 0
    nodes[0] = start
    pos[start] = 0
    size = 1
    closed = 0
    todo = np.empty(8, np.int64)
    while size > 0:
        u = nodes[0]
        size -= 1
        if size > 0:
            _sift_down(keys, nodes, pos, size, keys[size], nodes[size])
        state[u] = 2
        closed += 1
        if u == goal:
            return _trace(parent, direction, width, goal), closed
        u_r, u_c = u // width, u % width
        for i in range(_successors(free, u, direction[u], width, todo)):
            d = todo[i]
            k = _jump(free, u, d, width, goal)
            if k == 0:
                continue
            v = u + k * (_D_ROW[d] * width + _D_COL[d])
            seen = state[v]
            if seen == 2:
                continue
            a = steps_a[u] + (0 if d >= 4 else k)
            b = steps_b[u] + (k if d >= 4 else 0)
            g = a + b * sqrt2
            if seen == 1 and g >= steps_a[v] + steps_b[v] * sqrt2:
                continue
            steps_a[v] = a
            steps_b[v] = b
            parent[v] = u
            direction[v] = d
            h_r, h_c = abs(u_r + k * _D_ROW[d] - goal_r), abs(u_c + k * _D_COL[d] - goal_c)
            key = _key(a + abs(h_r - h_c), b + min(h_r, h_c), g)
            if seen == 1:
                _sift_up(keys, nodes, pos, pos[v], key, v)
            else:
                state[v] = 1
                _sift_up(keys, nodes, pos, size, key, v)
                size += 1
    return np.empty(0, np.int64), closed


@njit(cache=True, nogil=True)
def _trace(parent, direction, width, goal):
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
        back = -(_D_ROW[direction[node]] * width + _D_COL[direction[node]])
        target = parent[node]
        while node != target:
            node += back
            i -= 1
            path[i] = node
    return path
