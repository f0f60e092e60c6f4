"""A marker on a map wall as a robot's camera sees it, from map geometry alone (an independent check
of the conventions: it never goes through `Placement`)."""

from __future__ import annotations

import math

import numpy as np

from rdbot.geometry import Pose


def marker_in_camera(robot: Pose, x: float, y: float, facing: float, side_m: float) -> np.ndarray:
    """The corners (TL, TR, BR, BL as printed) of the square of a marker at (x, y) facing `facing`,
    hung at the lens's height, in the camera frame (x right, y down, z forward) of a camera at `robot`."""
    right = np.array([math.sin(facing), -math.cos(facing)])  # the viewer's right, facing the marker
    half = side_m / 2
    corners = []
    for sx, up in ((-1, 1), (1, 1), (1, -1), (-1, -1)):
        px, py = np.array([x, y]) + sx * half * right
        dx, dy = px - robot.x, py - robot.y
        forward = dx * math.cos(robot.theta) + dy * math.sin(robot.theta)
        rightward = -dx * math.sin(robot.theta) + dy * math.cos(robot.theta)
        corners.append((rightward, -up * half, forward))
    return np.array(corners)
