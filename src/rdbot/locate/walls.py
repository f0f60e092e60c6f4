"""Wall matching: the rangers, read against the floor plan, correct the drift between markers.

Between markers the estimate drifts: a degree of heading error is 50 cm sideways after 30 m of
corridor, and the base's distance estimate (no encoders) is off by a few percent. The rangers say
where the robot truly is; the plan says where the estimate thinks it is:

- sideways: when the left and right readings agree with the plan on the corridor (the widths
  match), their difference is the sideways error; where only one wall answers (a door, a
  crossing), that wall alone is used if it is close to where the plan puts it; a wall is used only
  where it faces the ranger squarely (the plan agrees across the beam), not met at a slant;
- heading: a sideways error that keeps growing while the robot drives between two walls means the
  heading is off; a little of it, in proportion to the distance driven, turns the estimate (one
  wall alone, at a door or a crossing, is more easily the wrong wall: it steers the heading less);
- along the way: a wall ahead (the end of a corridor, a junction's far wall) that the plan also
  has ahead, within the estimate's own uncertainty, corrects the distance driven - only while the
  side walls match too (a robot turning at a crossing sees walls the plan ray does not).

Each packet takes off only a fraction of each error; readings that match nothing are ignored
(a person beside or ahead of the robot changes nothing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from rdbot.geometry import Pose


@dataclass(frozen=True, slots=True)
class WallMatchConfig:
    """How far to trust the side rangers against the plan."""

    sensor_offset_m: float = 0.22  # rangers sit on the rim: a reading is measured from there
    max_range_m: float = 1.5  # beyond this a side reading is too wide-beamed to place a wall
    width_tolerance_m: float = 0.25  # measured and planned corridor widths must agree this well
    side_tolerance_m: float = 0.30  # a lone wall must be this close to where the plan puts it
    gain: float = 0.15  # share of the sideways error taken off per packet (20 Hz: ~0.3 s to half)
    heading_gain: float = 2.0  # radians turned per metre of sideways error per metre driven
    lone_heading_share: float = 0.3  # one wall alone steers the heading this much less
    front_max_m: float = 1.8  # a wall ahead is used up to this reading
    along_gain: float = 0.1  # share of the along-the-way error taken off per packet
    along_tolerance_max_m: float = 0.8  # the widest disagreement ever taken for the same wall ahead
    cone_half_angle: float = math.radians(7.5)  # the front ranger's beam: the wall must face it squarely
    square_tolerance_m: float = 0.08  # across the beam, the planned wall may vary this much


@dataclass(frozen=True, slots=True)
class WallFix:
    """A correction to add to the estimate: metres in the map frame, radians clockwise."""

    dx: float
    dy: float
    dtheta: float = 0.0


@njit(cache=True)
def _march(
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
def _square(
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
    low = _march(walls, mpp, x, y, math.cos(low_angle), math.sin(low_angle), step, reach)
    if low < 0:
        return -1.0
    mid = _march(walls, mpp, x, y, math.cos(angle), math.sin(angle), step, reach)
    if mid < 0 or abs(mid - low) > square_tolerance:
        return -1.0
    high = _march(walls, mpp, x, y, math.cos(high_angle), math.sin(high_angle), step, reach)
    if high < 0 or max(low, mid, high) - min(low, mid, high) > square_tolerance:
        return -1.0
    return mid


@njit(cache=True)
def _match(
    walls: np.ndarray, mpp: float, step: float, reach: float, settings: tuple[float, ...],
    x: float, y: float, theta: float, left_m: float, right_m: float, front_m: float,
    driven_m: float, along_tolerance_m: float,
) -> tuple[bool, float, float, float]:
    """`WallMatcher.correction` in one compiled call: (found, dx, dy, dtheta); see the module docstring.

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
        plan_left = _square(walls, mpp, x, y, theta + -math.pi / 2, cone, square_tolerance, step, reach)
    if has_right:
        plan_right = _square(walls, mpp, x, y, theta + math.pi / 2, cone, square_tolerance, step, reach)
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
        plan = _square(walls, mpp, x, y, theta, cone, square_tolerance, step, reach)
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


class WallMatcher:
    """Sideways corrections from the left and right readings against a wall raster (True = wall)."""

    def __init__(
        self, walls: np.ndarray, meters_per_pixel: float, config: WallMatchConfig | None = None
    ) -> None:
        self._walls = walls
        self._mpp = meters_per_pixel
        self._config = c = config or WallMatchConfig()
        self._reach = c.sensor_offset_m + max(c.max_range_m, c.front_max_m) + c.along_tolerance_max_m
        self._step = max(meters_per_pixel, 0.01)
        self._settings = tuple(float(getattr(c, f.name)) for f in fields(c))  # the kernel's settings

    def distance(self, x: float, y: float, angle: float) -> float | None:
        """From (x, y) along `angle`, metres to the first wall pixel; None if none within reach."""
        dx, dy = math.cos(angle), math.sin(angle)
        found = _march(self._walls, self._mpp, x, y, dx, dy, self._step, self._reach)
        return None if found < 0 else found

    def correction(
        self,
        pose: Pose,
        left_m: float,
        right_m: float,
        front_m: float = math.inf,
        *,
        driven_m: float = 0.0,
        along_tolerance_m: float = 0.3,
    ) -> WallFix | None:
        """What to add to `pose` after driving `driven_m` straight, or None when nothing matches the plan.

        `left_m`, `right_m` and `front_m` are the rangers' readings, metres (infinite: none).
        `along_tolerance_m` is how far a wall ahead may be from where the plan puts it and still be
        taken for the same wall: the estimate's own position uncertainty is a good figure.
        """
        found, dx, dy, dtheta = _match(
            self._walls, self._mpp, self._step, self._reach, self._settings,
            pose.x, pose.y, pose.theta, left_m, right_m, front_m, driven_m, along_tolerance_m,
        )
        return WallFix(dx, dy, dtheta) if found else None
