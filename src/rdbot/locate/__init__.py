"""Where the robot is: IMU and odometry dead reckoning, recalibrated on ArUco markers (SPEC §3)."""

from rdbot.locate.localiser import Localiser, LocaliserConfig, SavedPose, Uncertainty
from rdbot.locate.markers import (
    MarkerLike,
    Recalibration,
    RecalKind,
    check_detection,
    sighted_heading,
    sighted_position,
    solve_pose,
)

__all__ = [
    "Localiser",
    "LocaliserConfig",
    "MarkerLike",
    "RecalKind",
    "Recalibration",
    "SavedPose",
    "Uncertainty",
    "check_detection",
    "sighted_heading",
    "sighted_position",
    "solve_pose",
]
