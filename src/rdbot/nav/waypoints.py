"""Waypoints from a cell path: collinear cells merged, optional line-of-sight smoothing, MAX_PATH bound."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from rdbot.nav.planner import Cell, check_grid

MAX_PATH = 300
"""Most waypoints a path may hold (SPEC §3); a longer one is refused, never truncated."""


class PathTooLong(ValueError):
    """The path needs more than MAX_PATH waypoints."""


def _step_error(cells: np.ndarray, i: int, what: str) -> ValueError:
    here, there = (tuple(cells[j].tolist()) for j in (i, i + 1))
    return ValueError(f"path step {i} -> {i + 1} from {here} to {there} {what}")


def _check_path(path: Sequence[Cell], blocked: np.ndarray) -> np.ndarray:
    """The path as an (n, 2) int array, after checking it is a legal walk on `blocked`."""
    try:
        cells = np.asarray(path, dtype=np.int64)
    except (TypeError, ValueError):
        raise ValueError("path must be a sequence of (row, col) integer pairs") from None
    if cells.ndim != 2 or cells.shape[1] != 2 or len(cells) == 0:
        raise ValueError(f"path must be a non-empty sequence of (row, col) pairs, got shape {cells.shape}")
    rows, cols = blocked.shape
    outside = np.flatnonzero((cells < 0).any(axis=1) | (cells[:, 0] >= rows) | (cells[:, 1] >= cols))
    if outside.size:
        i = int(outside[0])
        raise ValueError(f"path cell {i} {tuple(cells[i].tolist())} is outside the {rows} x {cols} map")
    walled = np.flatnonzero(blocked[cells[:, 0], cells[:, 1]])
    if walled.size:
        i = int(walled[0])
        raise ValueError(f"path cell {i} {tuple(cells[i].tolist())} is blocked")
    steps = np.diff(cells, axis=0)
    bad = np.flatnonzero(np.abs(steps).max(axis=1) != 1)
    if bad.size:
        raise _step_error(cells, int(bad[0]), "is not a move to a neighbouring cell")
    diagonal = np.flatnonzero((steps != 0).all(axis=1))
    cut = diagonal[
        blocked[cells[diagonal, 0] + steps[diagonal, 0], cells[diagonal, 1]]
        | blocked[cells[diagonal, 0], cells[diagonal, 1] + steps[diagonal, 1]]
    ]
    if cut.size:
        raise _step_error(cells, int(cut[0]), "cuts the corner of a blocked cell")
    return cells


def waypoints(path: Sequence[Cell], blocked: np.ndarray, smooth: bool = False) -> list[Cell]:
    """The turning points of a cell path (start and goal kept), at most MAX_PATH of them.

    `smooth=True` also drops every waypoint the robot can skip in a straight line: a shortcut is
    taken only if every cell the segment between the two cell centres touches is free, both cells
    at an exact corner crossing included, so it never crosses a wall nor cuts a corner.
    Raises PathTooLong if more than MAX_PATH waypoints remain, ValueError if `path` is not a
    legal walk on `blocked` (as `astar` returns).
    """
    grid = check_grid(blocked)
    return corners(_check_path(path, grid), grid, smooth)


def corners(cells: np.ndarray, blocked: np.ndarray, smooth: bool = False) -> list[Cell]:
    """`waypoints` of a path known to be a legal walk on `blocked`: `planner.astar_cells`' answer, an
    (n, 2) int64 array, taken without the walk's checks (a replan every 2 s while driving)."""
    grid = check_grid(blocked)
    if smooth:
        keep = _shortcuts(grid, cells[:, 0].copy(), cells[:, 1].copy())
    else:
        steps = np.diff(cells, axis=0)
        turns = np.flatnonzero((steps[1:] != steps[:-1]).any(axis=1)) + 1
        keep = np.unique(np.concatenate(([0], turns, [len(cells) - 1])))
    if len(keep) > MAX_PATH:
        how = "even after smoothing" if smooth else "after merging collinear cells (try smooth=True)"
        raise PathTooLong(f"the path needs {len(keep)} waypoints {how}, more than MAX_PATH = {MAX_PATH}")
    kept = cells[keep]
    return list(zip(kept[:, 0].tolist(), kept[:, 1].tolist(), strict=True))


@njit(cache=True, nogil=True)
def _line_clear(blocked, r0, c0, r1, c1):
    """True if every cell the segment between the two cell centres touches is free (supercover)."""
    n_r, n_c = abs(r1 - r0), abs(c1 - c0)
    s_r = 1 if r1 > r0 else -1
    s_c = 1 if c1 > c0 else -1
    r, c = r0, c0
    i_r = i_c = 0
    while i_r < n_r or i_c < n_c:
        # The segment crosses the next column boundary at t = (i_c + ½) / n_c, the next row one at
        # t = (i_r + ½) / n_r; compared exactly in integers.
        by_col, by_row = (1 + 2 * i_c) * n_r, (1 + 2 * i_r) * n_c
        if by_col == by_row:
            if blocked[r, c + s_c] or blocked[r + s_r, c]:
                return False
            r += s_r
            c += s_c
            i_r += 1
            i_c += 1
        elif by_col < by_row:
            c += s_c
            i_c += 1
        else:
            r += s_r
            i_r += 1
        if blocked[r, c]:
            return False
    return True


@njit(cache=True, nogil=True)
def _shortcuts(blocked, rows, cols):
    """Indices of the cells kept by greedy line-of-sight smoothing (first and last included)."""
    n = rows.size
    keep = np.empty(n, np.int64)
    keep[0] = 0
    count = 1
    anchor = 0
    for k in range(2, n):
        if not _line_clear(blocked, rows[anchor], cols[anchor], rows[k], cols[k]):
            anchor = k - 1
            keep[count] = anchor
            count += 1
    if n > 1:
        keep[count] = n - 1
        count += 1
    return keep[:count]
