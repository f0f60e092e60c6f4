"""Localisation arithmetic: IMU heading with its int16 wrap, odometry, marker fixes, uncertainty."""

import math
from dataclasses import dataclass

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.geometry import Detection, Pose
from rdbot.locate import Localiser, RecalKind, imu_delta_deg


@dataclass(frozen=True, slots=True)
class _Marker:
    x: float
    y: float
    facing: float
    pose: Pose


# A marker on a wall at (5, 2) facing down (+y, θ = π/2); the robot reads it standing 1 m in front,
# facing up at it (θ = -π/2).
REGISTRY = {7: _Marker(5.0, 2.0, math.pi / 2, Pose(5.0, 3.0, -math.pi / 2))}


def _close(a: Pose, b: Pose) -> bool:
    return math.isclose(a.x, b.x, abs_tol=1e-9) and math.isclose(a.y, b.y, abs_tol=1e-9) and math.isclose(
        math.cos(a.theta - b.theta), 1.0, abs_tol=1e-12
    )


def test_first_imu_reading_sets_the_reference_only():
    loc = Localiser(Pose(1.0, 2.0, 0.0))
    loc.update(1234, 0, 0.0)
    assert loc.pose == Pose(1.0, 2.0, 0.0)


def test_clockwise_imu_turn_increases_theta():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    loc.update(10, 0, 0.0)
    loc.update(100, 0, 0.05)
    assert math.isclose(loc.pose.theta, math.radians(90))


@pytest.mark.parametrize(
    ("previous", "current", "delta"),
    [(32767, -32768, 1), (-32768, 32767, -1), (32760, -32766, 10), (-32766, 32760, -10), (5, -5, -10)],
)
def test_imu_delta_crosses_the_int16_wrap(previous, current, delta):
    assert imu_delta_deg(previous, current) == delta


def test_heading_survives_the_wrap_while_turning():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    loc.update(32700, 0, 0.0)
    loc.update(-32700, 0, 0.05)  # 136 degrees clockwise through the wrap
    assert math.isclose(loc.pose.theta, math.radians(136))


def test_odometry_advances_along_the_heading():
    loc = Localiser(Pose(1.0, 1.0, 0.0))
    loc.update(0, 0, 0.0)
    loc.update(0, 50, 0.05)  # 50 cm along +x
    loc.update(90, 0, 0.10)  # turn to +y (clockwise, y down)
    loc.update(90, -20, 0.15)  # 20 cm backwards
    assert _close(loc.pose, Pose(1.5, 0.8, math.pi / 2))


def test_a_turn_and_a_move_in_one_packet_use_the_midway_heading():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    loc.update(0, 0, 0.0)
    loc.update(60, 100, 0.05)
    assert _close(loc.pose, Pose(math.cos(math.radians(30)), math.sin(math.radians(30)), math.radians(60)))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(-128, 127), max_size=40))
def test_straight_line_distance_is_the_sum_of_deltas(deltas):
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    loc.update(0, 0, 0.0)
    for i, d in enumerate(deltas):
        loc.update(0, d, 0.05 * (i + 1))
    assert math.isclose(loc.pose.x, sum(deltas) / 100.0, abs_tol=1e-9)
    assert loc.pose.y == 0.0
    assert math.isclose(loc.uncertainty.since_fix_m, sum(abs(d) for d in deltas) / 100.0, abs_tol=1e-9)


def test_id_only_detection_overrides_with_the_calibrated_pose():
    loc = Localiser(Pose(4.0, 3.0, 0.0))
    fix = loc.recalibrate(Detection(7), REGISTRY, 1.0)
    assert fix.kind is RecalKind.ID_ONLY
    assert loc.pose == REGISTRY[7].pose
    assert math.isclose(fix.correction_m, 1.0)
    assert math.isclose(fix.correction_deg, -90.0)


def test_range_and_bearing_with_yaw_solve_the_pose_from_the_marker():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    # Robot at (4, 4) facing -y (θ = -π/2); the marker at (5, 2) is 45° to its right... set up exactly:
    # sight direction from (4, 4) to (5, 2) is atan2(-2, 1); bearing = sight - θ.
    theta = -math.pi / 2
    sight = math.atan2(-2.0, 1.0)
    yaw = math.pi / 2 - math.pi - theta  # marker facing = θ + π + yaw
    fix = loc.recalibrate(Detection(7, math.hypot(1.0, 2.0), sight - theta, yaw), REGISTRY, 1.0)
    assert fix.kind is RecalKind.RANGE_BEARING
    assert _close(loc.pose, Pose(4.0, 4.0, theta))
    assert math.isclose(fix.correction_m, math.hypot(4.0, 4.0))


def test_range_and_bearing_without_yaw_keep_the_current_heading():
    theta = math.radians(-80)
    loc = Localiser(Pose(9.0, 9.0, theta))
    fix = loc.recalibrate(Detection(7, 2.0, math.radians(-10)), REGISTRY, 1.0)
    assert _close(loc.pose, Pose(5.0, 4.0, theta))  # sight straight up: θ + bearing = -90°
    assert fix.correction_deg == 0.0


def test_unknown_marker_changes_nothing_but_is_reported():
    loc = Localiser(Pose(1.0, 2.0, 0.5))
    fix = loc.recalibrate(Detection(99, 1.0, 0.0), REGISTRY, 1.0)
    assert fix.kind is RecalKind.UNKNOWN_MARKER
    assert fix.marker_id == 99
    assert loc.pose == Pose(1.0, 2.0, 0.5)
    assert fix.correction_m == 0.0


@pytest.mark.parametrize(
    ("detection", "field"),
    [
        (Detection(7, -1.0, 0.0), "range_m"),
        (Detection(7, float("nan"), 0.0), "range_m"),
        (Detection(7, 1.0, None), "bearing"),
        (Detection(7, 1.0, 0.0, float("inf")), "yaw"),
        (Detection("7"), "marker_id"),  # type: ignore[arg-type]
    ],
)
def test_bad_detection_is_refused_naming_the_field(detection, field):
    loc = Localiser(Pose(1.0, 2.0, 0.5))
    with pytest.raises(ValueError, match=field):
        loc.recalibrate(detection, REGISTRY, 1.0)
    assert loc.pose == Pose(1.0, 2.0, 0.5)


def test_uncertainty_grows_with_distance_and_resets_on_a_fix():
    loc = Localiser(Pose(0.0, 3.0, 0.0))
    loc.update(0, 0, 0.0)
    start = loc.uncertainty.position_m
    for i in range(20):
        loc.update(0, 50, 0.1 * (i + 1))  # 10 m
    grown = loc.uncertainty
    assert math.isclose(grown.position_m - start, 10.0 * 0.05)
    assert grown.heading > math.radians(5.0)  # drifted with time since the fix
    loc.recalibrate(Detection(7, 1.0, 0.0, 0.0), REGISTRY, 3.0)
    fixed = loc.uncertainty
    assert fixed.since_fix_m == 0.0
    assert fixed.position_m < grown.position_m / 5
    assert math.isclose(fixed.heading, math.radians(3.0))
