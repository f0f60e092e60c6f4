"""Wall matching: the side rangers, read against the floor plan, correct the sideways drift.

Between markers the estimate drifts: a degree of heading error is 50 cm sideways after 30 m of
corridor. The base centres itself between the walls, so the left and right readings say where
the robot truly is across the corridor; the plan says where the estimate thinks it is. When both
agree on the corridor (the widths match), the difference is the sideways error, and a fraction of
it is taken off at each packet. Where only one wall answers (a door, a crossing), that wall alone
is used if it is close to where the plan puts it; readings that match nothing are ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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


class WallMatcher:
    """Sideways corrections from the left and right readings against a wall raster (True = wall)."""

    def __init__(
        self, walls: np.ndarray, meters_per_pixel: float, config: WallMatchConfig | None = None
    ) -> None:
        self._walls = walls
        self._mpp = meters_per_pixel
        self._config = c = config or WallMatchConfig()
        reach = c.sensor_offset_m + c.max_range_m + c.side_tolerance_m
        self._steps = np.arange(0.0, reach, max(meters_per_pixel, 0.01))

    def distance(self, x: float, y: float, angle: float) -> float | None:
        """From (x, y) along `angle`, metres to the first wall pixel; None if none within reach."""
        px = (x + self._steps * math.cos(angle)) / self._mpp
        py = (y + self._steps * math.sin(angle)) / self._mpp
        rows, cols = py.astype(np.intp), px.astype(np.intp)
        height, width = self._walls.shape
        outside = (px < 0) | (py < 0) | (rows >= height) | (cols >= width)
        hit = outside.copy()
        inside = ~outside
        hit[inside] = self._walls[rows[inside], cols[inside]]
        first = int(np.argmax(hit))
        return float(self._steps[first]) if hit[first] else None

    def correction(self, pose: Pose, left_cm: int, right_cm: int) -> tuple[float, float] | None:
        """The (dx, dy) to add to `pose`, or None when the readings cannot be matched to the plan."""
        c = self._config
        left = self._reading(left_cm)
        right = self._reading(right_cm)
        if left is None and right is None:
            return None
        to_left, to_right = pose.theta - math.pi / 2, pose.theta + math.pi / 2
        plan_left = self.distance(pose.x, pose.y, to_left)
        plan_right = self.distance(pose.x, pose.y, to_right)
        shift: float | None = None  # metres toward the robot's right
        if left is not None and right is not None and plan_left is not None and plan_right is not None:
            if abs((left + right) - (plan_left + plan_right)) <= c.width_tolerance_m:
                shift = ((left - right) - (plan_left - plan_right)) / 2.0
        elif left is not None and plan_left is not None and abs(left - plan_left) <= c.side_tolerance_m:
            shift = left - plan_left
        elif right is not None and plan_right is not None and abs(right - plan_right) <= c.side_tolerance_m:
            shift = plan_right - right
        if shift is None:
            return None
        step = c.gain * shift
        return step * math.cos(to_right), step * math.sin(to_right)

    def _reading(self, cm: int) -> float | None:
        metres = cm / 100.0
        if not 0.02 <= metres <= self._config.max_range_m:
            return None
        return metres + self._config.sensor_offset_m
