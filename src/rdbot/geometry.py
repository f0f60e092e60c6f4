"""Poses and angles in the map frame (SPEC §3): metres, radians, x right, y down, θ clockwise."""

from __future__ import annotations

import math
from dataclasses import dataclass


def wrap_angle(theta: float) -> float:
    """The same angle in (-π, π]."""
    if -math.pi < theta <= math.pi:  # already wrapped (most calls): the remainder would be theta itself
        return theta
    wrapped = math.remainder(theta, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True, slots=True)
class Pose:
    """Where the robot (or a marker) stands: x, y in metres, heading θ in radians from +x toward +y."""

    x: float
    y: float
    theta: float = 0.0

    def distance_to(self, other: Pose) -> float:
        """Straight-line distance in metres between the two positions."""
        return math.hypot(other.x - self.x, other.y - self.y)

    def advanced(self, distance: float) -> Pose:
        """This pose moved `distance` metres along its heading (odometry: x += d·cos θ, y += d·sin θ)."""
        return Pose(
            self.x + distance * math.cos(self.theta),
            self.y + distance * math.sin(self.theta),
            self.theta,
        )


@dataclass(frozen=True, slots=True)
class Detection:
    """A marker seen by the phone camera.

    `range_m`, `bearing` and `yaw` are optional (the seed's phone API sends only the id):
    - range_m: camera-to-marker distance in metres;
    - bearing: direction of the marker from the robot's heading, radians, positive clockwise;
    - yaw: the marker's turn as the camera sees it, radians, 0 when it faces the camera
      squarely, positive clockwise. The marker's facing in the map is then θ + π + yaw.
    """

    marker_id: int
    range_m: float | None = None
    bearing: float | None = None
    yaw: float | None = None

    @classmethod
    def from_degrees(
        cls, marker_id: int, range_m: float | None, bearing_deg: float | None, yaw_deg: float | None
    ) -> Detection:
        """A detection as the camera reports it (GET /aruco, a camera frame): angles in degrees."""
        return cls(
            marker_id, range_m, None if bearing_deg is None else math.radians(bearing_deg),
            None if yaw_deg is None else math.radians(yaw_deg),
        )
