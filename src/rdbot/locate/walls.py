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
        from rdbot.locate.wallrays import march  # numba loads with the first reading, not at start

        dx, dy = math.cos(angle), math.sin(angle)
        found = march(self._walls, self._mpp, x, y, dx, dy, self._step, self._reach)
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
        from rdbot.locate.wallrays import match  # numba loads with the first reading, not at start

        found, dx, dy, dtheta = match(
            self._walls, self._mpp, self._step, self._reach, self._settings,
            pose.x, pose.y, pose.theta, left_m, right_m, front_m, driven_m, along_tolerance_m,
        )
        return WallFix(dx, dy, dtheta) if found else None
