"""Marker recalibration (SPEC §3): the pose a detection implies, and the event that reports it."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Protocol

from rdbot.geometry import Detection, Pose, wrap_angle


class MarkerLike(Protocol):
    """What recalibration needs of a registry entry: where the marker is, and where to stand for it."""

    @property
    def x(self) -> float: ...

    @property
    def y(self) -> float: ...

    @property
    def facing(self) -> float: ...

    @property
    def pose(self) -> Pose: ...


class RecalKind(enum.Enum):
    """How a detection placed the robot."""

    ID_ONLY = "id_only"  # the marker's calibrated pose, as the seed does
    RANGE_BEARING = "range_bearing"  # solved from the marker's own position (and facing, with yaw)
    UNKNOWN_MARKER = "unknown_marker"  # no such id in the registry: nothing changed


@dataclass(frozen=True, slots=True)
class Recalibration:
    """One detection's effect on the pose: before, after, and the size of the correction."""

    marker_id: int
    kind: RecalKind
    before: Pose
    after: Pose

    @property
    def correction_m(self) -> float:
        """How far the position moved, metres."""
        return self.before.distance_to(self.after)

    @property
    def correction_deg(self) -> float:
        """How far the heading turned, degrees in (-180, 180], positive clockwise."""
        return math.degrees(wrap_angle(self.after.theta - self.before.theta))

    def as_dict(self) -> dict[str, object]:
        """JSON-able form for dashboards and the audit trail."""
        return {
            "marker": self.marker_id,
            "kind": self.kind.value,
            "x": self.after.x,
            "y": self.after.y,
            "angle": math.degrees(self.after.theta),
            "correction_m": self.correction_m,
            "correction_deg": self.correction_deg,
        }


def check_detection(detection: Detection) -> None:
    """Raise ValueError naming the field if a detection's measurements are not usable numbers."""
    if isinstance(detection.marker_id, bool) or not isinstance(detection.marker_id, int):
        raise ValueError(f"detection marker_id must be an integer, got {detection.marker_id!r}")
    for name in ("range_m", "bearing", "yaw"):
        value = getattr(detection, name)
        if value is not None and not (isinstance(value, int | float) and math.isfinite(value)):
            raise ValueError(f"detection {name} must be a finite number or absent, got {value!r}")
    if detection.range_m is not None and detection.range_m <= 0:
        raise ValueError(f"detection range_m must be positive (metres), got {detection.range_m!r}")
    if (detection.range_m is None) != (detection.bearing is None):
        raise ValueError("detection range_m and bearing come together: give both or neither")


def sighted_heading(detection: Detection, marker: MarkerLike) -> float | None:
    """The robot heading a detection's yaw implies (marker facing = θ + π + yaw); None without a yaw."""
    if detection.yaw is None:
        return None
    return wrap_angle(marker.facing - math.pi - detection.yaw)


def sighted_position(detection: Detection, marker: MarkerLike, heading: float) -> tuple[float, float]:
    """Where the robot stands if it sees `marker` at the detection's range and bearing, heading `heading`."""
    if detection.range_m is None or detection.bearing is None:
        raise ValueError(f"detection of marker {detection.marker_id}: range_m and bearing are needed here")
    sight = heading + detection.bearing
    return marker.x - detection.range_m * math.cos(sight), marker.y - detection.range_m * math.sin(sight)


def solve_pose(detection: Detection, marker: MarkerLike, heading: float) -> Pose:
    """The robot pose a detection of `marker` implies on its own (see `Detection` for the conventions).

    Id only: the marker's calibrated pose. With range and bearing: the marker's position minus the
    sighting vector; the heading comes from the yaw or, without a yaw, is the current `heading`.
    """
    if detection.range_m is None:
        return marker.pose
    theta = sighted_heading(detection, marker)
    theta = heading if theta is None else theta
    return Pose(*sighted_position(detection, marker, theta), theta)
