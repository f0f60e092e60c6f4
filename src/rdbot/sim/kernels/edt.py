"""Exact Euclidean distance transform of a bool raster (Felzenszwalb-Huttenlocher, compiled by numba)."""

from __future__ import annotations

import numba
import numpy as np

_FAR = 1e20


@numba.njit(cache=True)
def _lower_envelope(f: np.ndarray, out: np.ndarray, v: np.ndarray, z: np.ndarray) -> None:
    """Squared distance transform of one row: out[q] = min_p (q - p)² + f[p]."""
    n = f.shape[0]
    k = 0
    v[0] = 0
    z[0] = -_FAR
    z[1] = _FAR
    for q in range(1, n):
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        while s <= z[k]:
            k -= 1
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = _FAR
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d = q - v[k]
        out[q] = d * d + f[v[k]]


@numba.njit(cache=True)
def _squared_edt(blocked: np.ndarray) -> np.ndarray:
    rows, cols = blocked.shape
    n = max(rows, cols)
    grid = np.empty((rows, cols), dtype=np.float64)
    f = np.empty(n, dtype=np.float64)
    out = np.empty(n, dtype=np.float64)
    v = np.empty(n, dtype=np.int64)
    z = np.empty(n + 1, dtype=np.float64)
    for c in range(cols):
        for r in range(rows):
            f[r] = 0.0 if blocked[r, c] else _FAR
        _lower_envelope(f[:rows], out[:rows], v, z)
        for r in range(rows):
            grid[r, c] = out[r]
    for r in range(rows):
        for c in range(cols):
            f[c] = grid[r, c]
        _lower_envelope(f[:cols], out[:cols], v, z)
        for c in range(cols):
            grid[r, c] = out[c]
    return grid


def distance_transform(blocked: np.ndarray) -> np.ndarray:
    """Distance in cells from each cell centre to the nearest blocked cell centre (0 on blocked cells).

    Exact, like `scipy.ndimage.distance_transform_edt(~blocked)`. A raster with no blocked cell at
    all has no finite distance: that is refused, since a floor always has walls.
    """
    blocked = np.asarray(blocked)
    if blocked.ndim != 2 or blocked.size == 0:
        raise ValueError(f"blocked must be a non-empty 2-D array, got shape {blocked.shape}")
    blocked = np.ascontiguousarray(blocked, dtype=np.bool_)
    if not blocked.any():
        raise ValueError("blocked has no blocked cell: give a raster with at least one wall")
    return np.sqrt(_squared_edt(blocked))
