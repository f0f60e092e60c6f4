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
from dataclasses import dataclass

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
        c = self._config
        left, right = self._reading(left_m), self._reading(right_m)
        sideways = self._sideways(pose, left, right)
        if sideways is None:
            return None  # not in a stretch of wall the plan agrees on: a wall ahead could be any wall
        corridor = left is not None and right is not None  # both walls: the heading cue is trustworthy
        heading_gain = c.heading_gain * (1.0 if corridor else c.lone_heading_share)
        along = self._along(pose, self._reading(front_m, c.front_max_m), along_tolerance_m)
        right, ahead = pose.theta + math.pi / 2, pose.theta
        step_side = c.gain * sideways
        step_ahead = c.along_gain * (along or 0.0)
        return WallFix(
            step_side * math.cos(right) + step_ahead * math.cos(ahead),
            step_side * math.sin(right) + step_ahead * math.sin(ahead),
            heading_gain * sideways * max(0.0, driven_m),
        )

    def _sideways(self, pose: Pose, left: float | None, right: float | None) -> float | None:
        """Metres the robot truly is to the right of the estimate, or None."""
        if left is None and right is None:
            return None
        c = self._config
        plan_left = self._square(pose, -math.pi / 2) if left is not None else None
        plan_right = self._square(pose, math.pi / 2) if right is not None else None
        if left is not None and right is not None and plan_left is not None and plan_right is not None:
            if abs((left + right) - (plan_left + plan_right)) <= c.width_tolerance_m:
                return ((left - right) - (plan_left - plan_right)) / 2.0
            return None
        if left is not None and plan_left is not None and abs(left - plan_left) <= c.side_tolerance_m:
            return left - plan_left
        if right is not None and plan_right is not None and abs(right - plan_right) <= c.side_tolerance_m:
            return plan_right - right
        return None

    def _square(self, pose: Pose, side: float) -> float | None:
        """The plan's distance from `pose` to the wall `side` radians off its heading, if that wall
        faces the ranger squarely (the plan agrees across its beam); else None.

        A wall met at a slant (the robot crossing a corridor, turning into one, at a corner) is no
        cue: the reading then changes more with the position along the wall than across it, and a
        person beside the robot, nearer than that wall, was taken for it - 0.4 m of sideways
        "correction" in a second (floor-f, seed 5150)."""
        c = self._config
        plans = [self.distance(pose.x, pose.y, pose.theta + side + k * c.cone_half_angle) for k in (-1, 0, 1)]
        if None in plans:
            return None
        if max(plans) - min(plans) > c.square_tolerance_m:
            return None
        return plans[1]

    def _along(self, pose: Pose, front: float | None, tolerance: float) -> float | None:
        """Metres the robot truly is ahead of the estimate, from a wall ahead, or None."""
        if front is None:
            return None
        c = self._config
        plans = [self.distance(pose.x, pose.y, pose.theta + k * c.cone_half_angle) for k in (-1, 0, 1)]
        if None in plans:
            return None
        plan = plans[1]
        if max(plans) - min(plans) > c.square_tolerance_m:  # not square on: the beam sees another wall
            return None
        if abs(plan - front) > min(tolerance, c.along_tolerance_max_m):
            return None
        return plan - front

    def _reading(self, metres: float, max_m: float | None = None) -> float | None:
        """A ranger's reading as metres from the robot's centre, or None when it places no wall."""
        if not 0.02 <= metres <= (self._config.max_range_m if max_m is None else max_m):
            return None
        return metres + self._config.sensor_offset_m
