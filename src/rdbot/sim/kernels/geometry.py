"""Compiled geometry: signed distances, the nearest thing, clearances and rays over the floor's scene.

A `scene` is (field, cell, discs, boxes) and a `raster` (walls, mpp), as `layout` names them;
`people` is any array whose rows begin with a disc (the walkers array is passed as it is).
Rays sphere-trace over the field while far from walls and, within a pixel of one by the field's
conservative bound, walk the fine raster's pixels (a grid traversal), so no wall, however thin,
is stepped over.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.layout import (
    BOX_HALF_LENGTH,
    BOX_HALF_WIDTH,
    BOX_THETA,
    BOX_X,
    BOX_Y,
    DISC_R,
    DISC_X,
    DISC_Y,
    OBSTACLE,
    PERSON,
    WALL,
)

# The bilinear field can overstate the distance to the nearest wall pixel by up to this many cells
# (0.15 from interpolating a cone, 0.21 from a blocked cell's corner lying farther than its side).
_OVERSTATE = 0.36
_SHAPE_HIT = 0.002  # metres: a ray this close to a disc or box has hit it


@numba.njit(cache=True)
def wall_sdf(field: np.ndarray, cell: float, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest wall, bilinear in the field; negative inside walls."""
    gx = x / cell + 0.5
    gy = y / cell + 0.5
    rows, cols = field.shape
    if not (0.0 <= gx < cols - 1 and 0.0 <= gy < rows - 1):
        return -cell
    j = int(gx)
    i = int(gy)
    fx = gx - j
    fy = gy - i
    top = field[i, j] * (1.0 - fx) + field[i, j + 1] * fx
    bottom = field[i + 1, j] * (1.0 - fx) + field[i + 1, j + 1] * fx
    return top * (1.0 - fy) + bottom * fy - 0.5 * cell


@numba.njit(cache=True)
def _disc_sdf(discs: np.ndarray, x: float, y: float) -> tuple[float, int]:
    best = math.inf
    which = -1
    for k in range(discs.shape[0]):
        dx, dy, r = x - discs[k, DISC_X], y - discs[k, DISC_Y], discs[k, DISC_R]
        if abs(dx) - r >= best or abs(dy) - r >= best:  # hypot is never below either side: not nearer
            continue
        d = math.hypot(dx, dy) - r
        if d < best:
            best = d
            which = k
    return best, which


@numba.njit(cache=True)
def _box_sdf(boxes: np.ndarray, x: float, y: float) -> tuple[float, int]:
    best = math.inf
    which = -1
    for k in range(boxes.shape[0]):
        c = math.cos(boxes[k, BOX_THETA])
        s = math.sin(boxes[k, BOX_THETA])
        dx = x - boxes[k, BOX_X]
        dy = y - boxes[k, BOX_Y]
        u = abs(c * dx + s * dy) - boxes[k, BOX_HALF_LENGTH]
        v = abs(-s * dx + c * dy) - boxes[k, BOX_HALF_WIDTH]
        outside = math.hypot(max(u, 0.0), max(v, 0.0))
        d = outside + min(max(u, v), 0.0)
        if d < best:
            best = d
            which = k
    return best, which


@numba.njit(cache=True)
def nearest(scene: tuple, people: np.ndarray, x: float, y: float) -> tuple[float, int, int]:
    """(distance, kind, index) of the nearest wall, obstacle or person to (x, y).

    `index` is the disc's row (obstacle discs first, then boxes after them) or the person's row.
    """
    field, cell, discs, boxes = scene
    best = wall_sdf(field, cell, x, y)
    kind = WALL
    index = -1
    d, k = _disc_sdf(discs, x, y)
    if d < best:
        best, kind, index = d, OBSTACLE, k
    d, k = _box_sdf(boxes, x, y)
    if d < best:
        best, kind, index = d, OBSTACLE, discs.shape[0] + k
    d, k = _disc_sdf(people, x, y)
    if d < best:
        best, kind, index = d, PERSON, k
    return best, kind, index


@numba.njit(cache=True)
def _shapes_sdf(scene: tuple, people: np.ndarray, x: float, y: float) -> float:
    _, _, discs, boxes = scene
    return min(_disc_sdf(discs, x, y)[0], _box_sdf(boxes, x, y)[0], _disc_sdf(people, x, y)[0])


@numba.njit(cache=True)
def clearance(scene: tuple, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the nearest wall or obstacle (people not counted)."""
    field, cell, discs, boxes = scene
    return min(wall_sdf(field, cell, x, y), min(_disc_sdf(discs, x, y)[0], _box_sdf(boxes, x, y)[0]))


@numba.njit(cache=True)
def clearances(scene: tuple, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Distance from each point (xs[k], ys[k]) to the nearest wall or obstacle."""
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        out[k] = clearance(scene, xs[k], ys[k])
    return out


@numba.njit(cache=True)
def _first_wall_pixel(
    raster: tuple, x0: float, y0: float, dx: float, dy: float, t0: float, t1: float
) -> float:
    """Where, in [t0, t1], the ray first enters a wall pixel (or leaves the raster); -1 if it does not.

    A grid traversal (Amanatides & Woo): every pixel the ray crosses is visited, however short the
    chord, so a one-pixel diagonal wall is never slipped through.
    """
    walls, mpp = raster
    rows, cols = walls.shape
    x = x0 + t0 * dx
    y = y0 + t0 * dy
    c = int(math.floor(x / mpp))
    r = int(math.floor(y / mpp))
    step_c = 1 if dx > 0 else -1
    step_r = 1 if dy > 0 else -1
    next_x = math.inf if dx == 0 else t0 + ((c + (dx > 0)) * mpp - x) / dx
    next_y = math.inf if dy == 0 else t0 + ((r + (dy > 0)) * mpp - y) / dy
    span_x = math.inf if dx == 0 else mpp / abs(dx)
    span_y = math.inf if dy == 0 else mpp / abs(dy)
    t = t0
    while t <= t1:
        if r < 0 or c < 0 or r >= rows or c >= cols or walls[r, c]:
            return t
        if next_x < next_y:
            c += step_c
            t = next_x
            next_x += span_x
        else:
            r += step_r
            t = next_y
            next_y += span_y
    return -1.0


@numba.njit(cache=True)
def trace(scene: tuple, raster: tuple, people: np.ndarray, x0: float, y0: float, angle: float,
          max_range: float) -> float:
    """How far the ray from (x0, y0) along `angle` goes before something, or max_range."""
    field, cell, _, _ = scene
    mpp = raster[1]
    dx = math.cos(angle)
    dy = math.sin(angle)
    least = 0.5 * mpp
    t = 0.0
    while t < max_range:
        x = x0 + t * dx
        y = y0 + t * dy
        shape = _shapes_sdf(scene, people, x, y)
        if shape < _SHAPE_HIT:
            return min(max(t + shape, 0.0), max_range)
        step = max(shape, least)
        if wall_sdf(field, cell, x, y) - _OVERSTATE * cell < mpp:  # near a wall: walk its pixels
            step = min(step, 4.0 * mpp)
            hit = _first_wall_pixel(raster, x0, y0, dx, dy, t, min(t + step, max_range))
            if hit >= 0.0:
                return min(hit, max_range)
        else:
            step = min(step, wall_sdf(field, cell, x, y) - _OVERSTATE * cell)
        t += step
    return max_range


@numba.njit(cache=True)
def cast_rays(scene: tuple, raster: tuple, people: np.ndarray, ox: np.ndarray, oy: np.ndarray,
              angles: np.ndarray, max_range: float, out: np.ndarray) -> None:
    """out[k] = how far the ray from (ox[k], oy[k]) along angles[k] goes before something, or max_range."""
    for k in range(angles.shape[0]):
        out[k] = trace(scene, raster, people, ox[k], oy[k], angles[k], max_range)
