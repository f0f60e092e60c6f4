"""Compiled geometry kernels: signed distances, clearances and sphere-traced rays over a wall field.

The wall field is a 2-D array of distances (metres) from each cell centre to the nearest blocked
cell centre, with a blocked border one cell wide around the map (so leaving the map is hitting a
wall). Row r, column c is the cell whose centre sits at ((c - 0.5) · cell, (r - 0.5) · cell) in the
map frame. Shapes come as float arrays: discs (n, 3) [x, y, radius]; boxes (m, 5)
[x, y, half_length, half_width, theta] (half_length along theta). Kinds of the nearest thing:
`WALL`, `OBSTACLE` (a disc or a box not on the map), `PERSON`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

WALL, OBSTACLE, PERSON = 0, 1, 2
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
        d = math.hypot(x - discs[k, 0], y - discs[k, 1]) - discs[k, 2]
        if d < best:
            best = d
            which = k
    return best, which


@numba.njit(cache=True)
def _box_sdf(boxes: np.ndarray, x: float, y: float) -> tuple[float, int]:
    best = math.inf
    which = -1
    for k in range(boxes.shape[0]):
        c = math.cos(boxes[k, 4])
        s = math.sin(boxes[k, 4])
        dx = x - boxes[k, 0]
        dy = y - boxes[k, 1]
        u = abs(c * dx + s * dy) - boxes[k, 2]
        v = abs(-s * dx + c * dy) - boxes[k, 3]
        outside = math.hypot(max(u, 0.0), max(v, 0.0))
        d = outside + min(max(u, v), 0.0)
        if d < best:
            best = d
            which = k
    return best, which


@numba.njit(cache=True)
def nearest(
    field: np.ndarray, cell: float, x: float, y: float,
    discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
) -> tuple[float, int, int]:
    """(distance, kind, index) of the nearest wall, obstacle or person to (x, y).

    `index` is the disc's row (obstacle discs first, then boxes after them) or the person's row.
    """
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
def _shapes_sdf(x: float, y: float, discs: np.ndarray, boxes: np.ndarray, people: np.ndarray) -> float:
    return min(_disc_sdf(discs, x, y)[0], _box_sdf(boxes, x, y)[0], _disc_sdf(people, x, y)[0])


@numba.njit(cache=True)
def _scene_sdf(
    field: np.ndarray, cell: float, x: float, y: float,
    discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
) -> float:
    return min(wall_sdf(field, cell, x, y), _shapes_sdf(x, y, discs, boxes, people))


@numba.njit(cache=True)
def _first_wall_pixel(
    walls: np.ndarray, mpp: float, x0: float, y0: float, dx: float, dy: float, t0: float, t1: float
) -> float:
    """Where, in [t0, t1], the ray first enters a wall pixel (or leaves the raster); -1 if it does not.

    A grid traversal (Amanatides & Woo): every pixel the ray crosses is visited, however short the
    chord, so a one-pixel diagonal wall is never slipped through.
    """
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
def _trace(
    field: np.ndarray, cell: float, walls: np.ndarray, mpp: float, x0: float, y0: float, dx: float,
    dy: float, max_range: float, discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
) -> float:
    least = 0.5 * mpp
    t = 0.0
    while t < max_range:
        x = x0 + t * dx
        y = y0 + t * dy
        shape = _shapes_sdf(x, y, discs, boxes, people)
        if shape < _SHAPE_HIT:
            return min(max(t + shape, 0.0), max_range)
        step = max(shape, least)
        if wall_sdf(field, cell, x, y) - _OVERSTATE * cell < mpp:  # near a wall: walk its pixels
            step = min(step, 4.0 * mpp)
            hit = _first_wall_pixel(walls, mpp, x0, y0, dx, dy, t, min(t + step, max_range))
            if hit >= 0.0:
                return min(hit, max_range)
        else:
            step = min(step, wall_sdf(field, cell, x, y) - _OVERSTATE * cell)
        t += step
    return max_range


@numba.njit(cache=True)
def cast_rays(
    field: np.ndarray, cell: float, walls: np.ndarray, mpp: float, ox: np.ndarray, oy: np.ndarray,
    angles: np.ndarray, max_range: float, discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[k] = how far the ray from (ox[k], oy[k]) along angles[k] goes before something, or max_range.

    Sphere tracing over the field while far from walls; within a pixel of one (by the field's
    conservative bound), a traversal of the fine raster itself, so walls are hit exactly where
    their pixels are and no wall, however thin, is stepped over.
    """
    for k in range(angles.shape[0]):
        out[k] = _trace(field, cell, walls, mpp, ox[k], oy[k], math.cos(angles[k]), math.sin(angles[k]),
                        max_range, discs, boxes, people)


@numba.njit(cache=True)
def clearances(
    field: np.ndarray, cell: float, xs: np.ndarray, ys: np.ndarray, discs: np.ndarray, boxes: np.ndarray,
) -> np.ndarray:
    """Distance from each point (xs[k], ys[k]) to the nearest wall or obstacle."""
    out = np.empty(xs.shape[0])
    no_people = np.zeros((0, 3))
    for k in range(xs.shape[0]):
        out[k] = _scene_sdf(field, cell, xs[k], ys[k], discs, boxes, no_people)
    return out


# Columns of the walkers' motion array (`people.Crowd.motion`, one row a walker).
VX, VY = 0, 1  # velocity, m/s
WANT_X, WANT_Y = 2, 3  # the velocity the walker wants, m/s
KEEP_OFF = 4  # the least distance kept to the robot's centre, m
ROOM = 5  # a lower bound on the walker's clearance to walls and obstacles, m (-inf: not known yet)
MOTION_COLUMNS = 6
_LIPSCHITZ = math.sqrt(2.0)  # the bilinear wall field changes at most this much per metre moved


@numba.njit(cache=True)
def advance_discs(
    pos: np.ndarray, motion: np.ndarray, dt: float, accel: float, field: np.ndarray, cell: float,
    discs: np.ndarray, boxes: np.ndarray, keep_x: float, keep_y: float,
) -> None:
    """Move walkers (rows of `pos`: x, y, radius) one step toward their wanted velocity, never into
    walls, obstacles, or the keep-off disc round (keep_x, keep_y), the robot.

    Velocity changes at most `accel · dt` per step (no teleporting); a blocked move tries sliding
    along x or y alone, and stops the walker if both are blocked. Walker k never comes closer than
    motion[k, KEEP_OFF] to the robot, unless it is already that close and moving away. The scene is
    only measured when motion[k, ROOM], the clearance known less what the walker has moved since,
    no longer proves a move free: the same moves, without a field lookup on most steps.
    """
    no_people = np.zeros((0, 3))
    limit = accel * dt
    for k in range(pos.shape[0]):
        dvx = motion[k, WANT_X] - motion[k, VX]
        dvy = motion[k, WANT_Y] - motion[k, VY]
        dv = math.hypot(dvx, dvy)
        if dv > limit:
            dvx *= limit / dv
            dvy *= limit / dv
        motion[k, VX] += dvx
        motion[k, VY] += dvy
        x, y, radius = pos[k, 0], pos[k, 1], pos[k, 2]
        was = math.hypot(x - keep_x, y - keep_y)
        moved = False
        for attempt in range(3):
            nx = x + motion[k, VX] * dt if attempt != 2 else x
            ny = y + motion[k, VY] * dt if attempt != 1 else y
            room = motion[k, ROOM] - _LIPSCHITZ * math.hypot(nx - x, ny - y)
            if room < radius:  # not proved free: measure
                room = _scene_sdf(field, cell, nx, ny, discs, boxes, no_people)
                if room < radius:
                    continue
            gap = math.hypot(nx - keep_x, ny - keep_y)
            if gap < motion[k, KEEP_OFF] and gap <= was:
                continue
            if attempt == 1:
                motion[k, VY] = 0.0
            elif attempt == 2:
                motion[k, VX] = 0.0
            pos[k, 0], pos[k, 1] = nx, ny
            motion[k, ROOM] = room
            moved = True
            break
        if not moved:
            motion[k, VX] = 0.0
            motion[k, VY] = 0.0


@numba.njit(cache=True)
def ranger_hits(
    field: np.ndarray, cell: float, walls: np.ndarray, mpp: float, x: float, y: float, theta: float,
    rim: float, mounts: np.ndarray,
    spread: np.ndarray, max_range: float, discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[i] = the nearest hit over the cone `spread` of the ranger on the rim at angle mounts[i]."""
    for i in range(mounts.shape[0]):
        direction = theta + mounts[i]
        ox = x + rim * math.cos(direction)
        oy = y + rim * math.sin(direction)
        best = max_range
        for j in range(spread.shape[0]):
            a = direction + spread[j]  # each ray only as far as the nearest hit so far: only nearer counts
            best = min(best, _trace(field, cell, walls, mpp, ox, oy, math.cos(a), math.sin(a), best, discs,
                                    boxes, people))
        out[i] = best
