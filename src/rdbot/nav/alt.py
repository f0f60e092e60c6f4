"""ALT (A*, Landmarks, Triangle inequality): landmark distances that sharpen the planner's JPS heuristic
on a grid it is asked about again."""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from numba import njit

from rdbot.nav import heap

LANDMARKS = 8
"""Landmarks per grid: 8 float64 per cell (one cache line); about 50 ms of CPU to build at 50,000 cells."""

KEEP = 2
"""Grids whose landmarks are kept (the site's grid, and one being edited)."""

NO_LANDMARKS = np.empty((1, 0), np.float64)


@dataclass(frozen=True, slots=True)
class Prepared:
    """What the planner keeps for a grid it was asked about twice (read-only, shared by threads)."""

    grid: np.ndarray  # a private copy of the grid
    free: np.ndarray  # the grid inverted, with a blocked border one cell wide
    landmarks: np.ndarray  # (padded cells, LANDMARKS) exact path costs, -1 where unreachable


def padded_free(grid: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """The grid inverted (True = free) inside a one-cell blocked border, in `out` if given."""
    if out is None:
        out = np.zeros((grid.shape[0] + 2, grid.shape[1] + 2), np.bool_)
    np.logical_not(grid, out=out[1:-1, 1:-1])
    return out


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()  # two copies and a memcmp: the fastest way


class GridCache:
    """The last KEEP grids seen at least twice, prepared; safe to share between threads.

    A grid met for the first time is only remembered (a copy); the second query on an identical
    grid prepares it (landmarks: about 50 ms of CPU at 50,000 cells), and every later one reuses that.
    Any change to the grid makes it a new grid.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._seen: np.ndarray | None = None
        self._prepared: list[Prepared] = []

    def lookup(self, grid: np.ndarray) -> Prepared | None:
        """The prepared form of `grid` (a C-contiguous bool array), or None the first time it is seen."""
        with self._lock:
            for i, known in enumerate(self._prepared):
                if _same(known.grid, grid):
                    self._prepared.insert(0, self._prepared.pop(i))
                    return known
            if self._seen is None or not _same(self._seen, grid):
                self._seen = grid.copy()
                return None
            free = padded_free(self._seen)
            known = Prepared(self._seen, free, build(free))
            self._prepared = [known, *self._prepared[: KEEP - 1]]
            self._seen = None
            return known


def build(free: np.ndarray) -> np.ndarray:
    """Exact path costs from LANDMARKS cells spread over the largest area of the padded grid `free`.

    Farthest-point placement: the first landmark is the area's first cell in row order (on its
    edge), each next one the cell of the area farthest from all the previous ones. Cells a
    landmark cannot reach hold -1.
    """
    width = free.shape[1]
    flat = free.ravel()
    area = _largest_area(flat, width)
    work = _DijkstraWork(flat.size)
    distances = np.empty((flat.size, LANDMARKS), np.float64)
    landmark = area[0]
    for i in range(LANDMARKS):
        distances[:, i] = _dijkstra(flat, width, landmark, work)
        nearest = distances[:, : i + 1].min(axis=1)
        landmark = area[np.argmax(nearest[area])]
    return distances


class _DijkstraWork:
    def __init__(self, n: int) -> None:
        self.state = np.empty(n, np.int8)
        self.steps_a = np.empty(n, np.int32)
        self.steps_b = np.empty(n, np.int32)
        self.pos = np.empty(n, np.int32)
        self.keys = np.empty(n, np.int64)
        self.nodes = np.empty(n, np.int32)


def _dijkstra(free: np.ndarray, width: int, source: int, work: _DijkstraWork) -> np.ndarray:
    return _dijkstra_kernel(
        free, width, source, work.state, work.steps_a, work.steps_b, work.pos, work.keys, work.nodes
    )


@njit(cache=True, nogil=True)
def _largest_area(free, width):
    """Cells of the largest connected free area (8 moves, no corner cutting), in index order."""
    n = free.size
    label = np.full(n, -1, np.int32)
    stack = np.empty(n, np.int32)
    best, best_size, count = -1, 0, 0
    for seed in range(n):
        if not free[seed] or label[seed] != -1:
            continue
        label[seed] = count
        stack[0] = seed
        top, size = 1, 0
        while top > 0:
            top -= 1
            u = stack[top]
            size += 1
            for d_row in (-1, 0, 1):
                for d_col in (-1, 0, 1):
                    v = u + d_row * width + d_col
                    if v == u or not free[v] or label[v] != -1:
                        continue
                    if d_row and d_col and not (free[u + d_row * width] and free[u + d_col]):
                        continue
                    label[v] = count
                    stack[top] = v
                    top += 1
        if size > best_size:
            best, best_size = count, size
        count += 1
    return np.flatnonzero(label == best)


@njit(cache=True, nogil=True)
def _dijkstra_kernel(free, width, source, state, steps_a, steps_b, pos, keys, nodes):
    """Exact cost a + b·√2 from `source` to every cell (-1 if unreachable), costs held as step counts."""
    sqrt2 = np.sqrt(2.0)
    state[:] = 0
    distance = np.full(free.size, -1.0)
    steps_a[source] = 0
    steps_b[source] = 0
    state[source] = 1
    size = heap.push(keys, nodes, pos, 0, 0, source)
    while size > 0:
        u, size = heap.pop(keys, nodes, pos, size)
        state[u] = 2
        distance[u] = steps_a[u] + steps_b[u] * sqrt2
        north, south, west, east = free[u - width], free[u + width], free[u - 1], free[u + 1]
        for k in range(8):
            if k < 4:
                ok = (north, south, west, east)[k]
                v = u + (-width, width, -1, 1)[k]
            else:
                ok = (north and west, north and east, south and west, south and east)[k - 4]
                v = u + (-width - 1, -width + 1, width - 1, width + 1)[k - 4]
            if not ok or not free[v] or state[v] == 2:
                continue
            diagonal = k >= 4
            a = steps_a[u] + (0 if diagonal else 1)
            b = steps_b[u] + (1 if diagonal else 0)
            g = a + b * sqrt2
            if state[v] == 1 and g >= steps_a[v] + steps_b[v] * sqrt2:
                continue
            steps_a[v] = a
            steps_b[v] = b
            if state[v] == 1:
                heap.decrease(keys, nodes, pos, heap.cost_key(g, 0.0), v)
            else:
                state[v] = 1
                size = heap.push(keys, nodes, pos, size, heap.cost_key(g, 0.0), v)
    return distance
