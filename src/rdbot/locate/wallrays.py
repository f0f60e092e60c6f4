"""The wall matcher's compiled rays (numba): `march` to the first wall pixel, `match` a whole correction.

`rdbot.locate.walls.WallMatcher` is the interface; these are its kernels, apart so that the brain
starts without importing numba (they load with the first reading matched).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def march(
    walls: np.ndarray, mpp: float, x: float, y: float, dx: float, dy: float, step: float, reach: float
) -> float:
    """Metres along (dx, dy) from (x, y) to the first wall pixel (off the plan counts), or -1."""
    height, width = walls.shape
    n = int(reach / step) + 1
    for i in range(n):
        d = i * step
        px = (x + d * dx) / mpp
        py = (y + d * dy) / mpp
        if px < 0 or py < 0:
            return d
        col, row = int(px), int(py)
        if row >= height or col >= width or walls[row, col]:
            return d
    return -1.0


@njit(cache=True)
def square(
    walls: np.ndarray, mpp: float, x: float, y: float, angle: float, cone: float, square_tolerance: float,
    step: float, reach: float,
) -> float:
    """The plan's distance from (x, y) along `angle` to the wall there if that wall faces the ranger
    squarely (the plan agrees, within `square_tolerance`, across the beam `cone` either side), else -1.

    A wall met at a slant (the robot crossing a corridor, turning into one, at a corner) is no cue: the
    reading then changes more with the position along the wall than across it, and a person beside
    the robot, nearer than that wall, was taken for it - 0.4 m of sideways "correction" in a second
    (floor-f, seed 5150)."""
    # Each ray only while the answer is open: a ray with no wall, or two that disagree already (the
    # spread of three is at least that of two, rounded too), settles it; the longest march is the one
    # that meets nothing.
    low_angle, high_angle = angle + -cone, angle + cone
    low = march(walls, mpp, x, y, math.cos(low_angle), math.sin(low_angle), step, reach)
    if low < 0:
        return -1.0
    mid = march(walls, mpp, x, y, math.cos(angle), math.sin(angle), step, reach)
    if mid < 0 or abs(mid - low) > square_tolerance:
        return -1.0
    high = march(walls, mpp, x, y, math.cos(high_angle), math.sin(high_angle), step, reach)
    if high < 0 or max(low, mid, high) - min(low, mid, high) > square_tolerance:
        return -1.0
    return mid


@njit(cache=True)
def match(
    walls: np.ndarray, mpp: float, step: float, reach: float, settings: tuple[float, ...],
    x: float, y: float, theta: float, left_m: float, right_m: float, front_m: float,
    driven_m: float, along_tolerance_m: float,
) -> tuple[bool, float, float, float]:
    """`WallMatcher.correction` in one compiled call: (found, dx, dy, dtheta); see `rdbot.locate.walls`.

    `settings` is `WallMatchConfig`'s fields in order. Readings outside a ranger's span place no wall.
    """
    (offset, max_range, width_tolerance, side_tolerance, gain, heading_gain, lone_share, front_max,
     along_gain, along_max, cone, square_tolerance) = settings
    has_left = 0.02 <= left_m <= max_range
    has_right = 0.02 <= right_m <= max_range
    if not has_left and not has_right:
        return False, 0.0, 0.0, 0.0
    left, right = left_m + offset, right_m + offset
    plan_left = plan_right = -1.0
    if has_left:
        plan_left = square(walls, mpp, x, y, theta + -math.pi / 2, cone, square_tolerance, step, reach)
    if has_right:
        plan_right = square(walls, mpp, x, y, theta + math.pi / 2, cone, square_tolerance, step, reach)
    # sideways: metres the robot truly is to the right of the estimate
    if has_left and has_right and plan_left >= 0 and plan_right >= 0:
        if abs((left + right) - (plan_left + plan_right)) > width_tolerance:
            return False, 0.0, 0.0, 0.0
        sideways = ((left - right) - (plan_left - plan_right)) / 2.0
    elif has_left and plan_left >= 0 and abs(left - plan_left) <= side_tolerance:
        sideways = left - plan_left
    elif has_right and plan_right >= 0 and abs(right - plan_right) <= side_tolerance:
        sideways = plan_right - right
    else:
        return False, 0.0, 0.0, 0.0  # not in a stretch of wall the plan agrees on: a wall ahead could be any
    corridor = has_left and has_right  # both walls: the heading cue is trustworthy
    turn_gain = heading_gain * (1.0 if corridor else lone_share)
    # along the way: metres the robot truly is ahead of the estimate, from a wall ahead
    along = 0.0
    if 0.02 <= front_m <= front_max:
        front = front_m + offset
        plan = square(walls, mpp, x, y, theta, cone, square_tolerance, step, reach)
        if plan >= 0 and abs(plan - front) <= min(along_tolerance_m, along_max):
            along = plan - front
    right_angle = theta + math.pi / 2
    step_side = gain * sideways
    step_ahead = along_gain * along
    return (
        True,
        step_side * math.cos(right_angle) + step_ahead * math.cos(theta),
        step_side * math.sin(right_angle) + step_ahead * math.sin(theta),
        turn_gain * sideways * max(0.0, driven_m),
    )
