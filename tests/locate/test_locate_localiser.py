"""Localisation arithmetic: IMU heading with its int16 wrap, odometry, marker fixes, uncertainty."""

import math
from dataclasses import dataclass

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from wire_feed import feed

from rdbot.geometry import Detection, Pose
from rdbot.locate import Localiser, LocaliserConfig, RecalKind, solve_pose
from rdbot.protocol.sensed import imu_delta_deg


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
    feed(loc, 1234, 0, 0.0)
    assert loc.pose == Pose(1.0, 2.0, 0.0)


def test_clockwise_imu_turn_increases_theta():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    feed(loc, 10, 0, 0.0)
    feed(loc, 100, 0, 0.05)
    assert math.isclose(loc.pose.theta, math.radians(90))


@pytest.mark.parametrize(
    ("previous", "current", "delta"),
    [(32767, -32768, 1), (-32768, 32767, -1), (32760, -32766, 10), (-32766, 32760, -10), (5, -5, -10)],
)
def test_imu_delta_crosses_the_int16_wrap(previous, current, delta):
    assert imu_delta_deg(previous, current) == delta


def test_heading_survives_the_wrap_while_turning():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    feed(loc, 32700, 0, 0.0)
    feed(loc, -32700, 0, 0.05)  # 136 degrees clockwise through the wrap
    assert math.isclose(loc.pose.theta, math.radians(136))


def test_odometry_advances_along_the_heading():
    loc = Localiser(Pose(1.0, 1.0, 0.0))
    feed(loc, 0, 0, 0.0)
    feed(loc, 0, 50, 0.05)  # 50 cm along +x
    feed(loc, 90, 0, 0.10)  # turn to +y (clockwise, y down)
    feed(loc, 90, -20, 0.15)  # 20 cm backwards
    assert _close(loc.pose, Pose(1.5, 0.8, math.pi / 2))


def test_a_turn_and_a_move_in_one_packet_use_the_midway_heading():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    feed(loc, 0, 0, 0.0)
    feed(loc, 60, 100, 0.05)
    assert _close(loc.pose, Pose(math.cos(math.radians(30)), math.sin(math.radians(30)), math.radians(60)))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(-128, 127), max_size=40))
def test_straight_line_distance_is_the_sum_of_deltas(deltas):
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    feed(loc, 0, 0, 0.0)
    for i, d in enumerate(deltas):
        feed(loc, 0, d, 0.05 * (i + 1))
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


# Robot at (4, 4) facing -y (θ = -π/2); the marker at (5, 2) seen along atan2(-2, 1).
THETA = -math.pi / 2
SIGHT = math.atan2(-2.0, 1.0)
YAW = math.pi / 2 - math.pi - THETA  # marker facing = θ + π + yaw
SIGHTING = Detection(7, math.hypot(1.0, 2.0), SIGHT - THETA, YAW)


def test_range_and_bearing_with_yaw_solve_the_pose_from_the_marker():
    assert _close(solve_pose(SIGHTING, REGISTRY[7], heading=1.0), Pose(4.0, 4.0, THETA))


def test_range_and_bearing_without_yaw_keep_the_current_heading():
    theta = math.radians(-80)
    solved = solve_pose(Detection(7, 2.0, math.radians(-10)), REGISTRY[7], theta)
    assert _close(solved, Pose(5.0, 4.0, theta))  # sight straight up: θ + bearing = -90°


def test_a_sighting_is_taken_whole_when_the_camera_is_far_more_certain():
    exact = LocaliserConfig(measured_position_m=1e-9, measured_heading=1e-9)
    loc = Localiser(Pose(0.0, 0.0, 0.0), exact)
    fix = loc.recalibrate(SIGHTING, REGISTRY, 1.0)
    assert fix.kind is RecalKind.RANGE_BEARING
    assert _close(loc.pose, Pose(4.0, 4.0, THETA))
    assert math.isclose(fix.correction_m, math.hypot(4.0, 4.0))
    assert math.isclose(fix.correction_deg, -90.0)


def test_a_sighting_is_weighed_against_dead_reckoning_by_their_errors():
    config = LocaliserConfig()
    loc = Localiser(Pose(4.2, 4.0, THETA + math.radians(4)), config)
    prior = loc.uncertainty
    loc.recalibrate(SIGHTING, REGISTRY, 0.0)
    k_heading = prior.heading**2 / (prior.heading**2 + config.measured_heading**2)
    theta = THETA + math.radians(4) * (1 - k_heading)
    sigma_heading = prior.heading * math.sqrt(1 - k_heading)
    measured = math.hypot(1.0, 2.0)
    x_seen = REGISTRY[7].x - measured * math.cos(theta + SIGHT - THETA)
    y_seen = REGISTRY[7].y - measured * math.sin(theta + SIGHT - THETA)
    sigma_seen = config.measured_position_m + measured * sigma_heading
    k = prior.position_m**2 / (prior.position_m**2 + sigma_seen**2)
    assert _close(loc.pose, Pose(4.2 + k * (x_seen - 4.2), 4.0 + k * (y_seen - 4.0), theta))
    assert math.isclose(loc.uncertainty.position_m, prior.position_m * math.sqrt(1 - k))
    assert math.isclose(loc.uncertainty.heading, sigma_heading)


def test_repeated_sightings_converge_on_the_marker_and_grow_more_certain():
    loc = Localiser(Pose(5.0, 5.0, THETA + 0.2))
    sigmas = []
    for i in range(30):
        loc.recalibrate(SIGHTING, REGISTRY, 0.1 * i)
        sigmas.append(loc.uncertainty.position_m)
    assert loc.pose.distance_to(Pose(4.0, 4.0)) < 0.01
    assert abs(loc.pose.theta - THETA) < math.radians(0.5)
    assert sigmas == sorted(sigmas, reverse=True)


def test_after_a_long_drive_a_sighting_corrects_almost_wholly():
    loc = Localiser(Pose(4.0, 14.0, THETA))
    feed(loc, 0, 0, 0.0)
    for i in range(20):
        feed(loc, 0, 50, 0.1 * (i + 1))  # 10 m toward -y: dead reckoning says (4, 4), truth is (4.5, 4)
    loc.recalibrate(Detection(7, math.hypot(0.5, 2.0), math.atan2(-2.0, 0.5) - THETA, YAW), REGISTRY, 2.0)
    assert loc.pose.x - 4.0 > 0.9 * 0.5 and math.isclose(loc.pose.y, 4.0, abs_tol=1e-9)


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
    feed(loc, 0, 0, 0.0)
    start = loc.uncertainty.position_m
    for i in range(20):
        feed(loc, 0, 50, 0.1 * (i + 1))  # 10 m
    grown = loc.uncertainty
    assert math.isclose(grown.position_m - start, 10.0 * 0.05)
    assert grown.heading > math.radians(5.0)  # drifted with time since the fix
    loc.recalibrate(Detection(7, 1.0, 0.0, 0.0), REGISTRY, 3.0)
    fixed = loc.uncertainty
    assert fixed.since_fix_m == 0.0
    assert fixed.position_m < grown.position_m / 5
    assert fixed.heading < math.radians(3.0)


def test_the_odometry_scale_is_learnt_from_fixes_after_straight_drives():
    # The base over-reports by 5 %: it says 6 m for each drive that truly covers 6 / 1.05 m, up
    # toward the marker of REGISTRY and back again; a sighting at each end tells the truth.
    exact = LocaliserConfig(measured_position_m=1e-9, measured_heading=1e-9)
    loc = Localiser(Pose(5.0, 20.0, -math.pi / 2), exact)
    feed(loc, 0, 0, 0.0)
    far = Detection(7, 1.0 + 6.0 / 1.05, 0.0, 0.0)
    near = Detection(7, 1.0, 0.0, 0.0)
    loc.recalibrate(far, REGISTRY, 0.0)
    for leg in range(10):
        for delta in (10, -10):
            for _ in range(60):
                feed(loc, 0, delta, leg)
            loc.recalibrate(near if delta > 0 else far, REGISTRY, leg)
    assert math.isclose(loc.odometry_scale, 1 / 1.05, rel_tol=0.01)


def test_turning_drives_teach_the_scale_nothing():
    exact = LocaliserConfig(measured_position_m=1e-9, measured_heading=1e-9)
    loc = Localiser(Pose(5.0, 3.0, -math.pi / 2), exact)
    feed(loc, 0, 0, 0.0)
    for packet in range(80):  # a full circle and more: no straight line in it
        feed(loc, packet * 6, 10, packet * 0.05)
    loc.recalibrate(Detection(7, 1.0, 0.0, 0.0), REGISTRY, 5.0)
    assert loc.odometry_scale == 1.0


def _drives(loc: Localiser, legs: int) -> None:
    """Legs of 6 m, reported exactly, toward REGISTRY's marker and back, an exact sighting at each end."""
    for leg in range(legs):
        for delta in (10, -10):
            for _ in range(60):
                feed(loc, 0, delta, leg)
            loc.recalibrate(Detection(7, 1.0 if delta > 0 else 7.0, 0.0, 0.0), REGISTRY, leg)


def _taught() -> Localiser:
    loc = Localiser(Pose(5.0, 9.0, -math.pi / 2))
    feed(loc, 0, 0, 0.0)
    loc.recalibrate(Detection(7, 7.0, 0.0, 0.0), REGISTRY, 0.0)
    _drives(loc, 4)
    assert abs(loc.odometry_scale - 1.0) < 0.002
    return loc


def _noisy_pass(good_sightings: int) -> float:
    """After four taught drives, 6 m more (reported exactly) to a first sighting 13 cm short, then
    `good_sightings` true ones as the robot passes the marker, then 2 m on: the scale taught."""
    loc = _taught()
    for _ in range(60):
        feed(loc, 0, 10, 10.0)
    loc.recalibrate(Detection(7, 1.0 - 0.13, 0.0, 0.0), REGISTRY, 10.0)
    for sighting in range(good_sightings):
        loc.recalibrate(Detection(7, 1.0, 0.0, 0.0), REGISTRY, 10.25 + 0.25 * sighting)
    for _ in range(20):  # the pass is over once the robot is 1.5 m past its last fix
        feed(loc, 0, -10, 13.0)
    return loc.odometry_scale


def test_one_noisy_sighting_moves_a_scale_several_drives_have_taught_by_little():
    # Issue 12: a sighting 13 cm short after 6 m taught the scale 1.3 % wrong in one go (0.6 of the
    # 2.2 % it showed); 30 m without a marker then made that 0.4 m. Weighed against four drives, it
    # moves the scale by a fraction of that.
    assert 1.0 < _noisy_pass(0) < 1.004


def test_a_drive_is_judged_by_where_its_pass_of_sightings_settles_not_by_its_first_sighting():
    # Issue 17: a pass's first sightings are far (2-2.5 m) and some 10 cm off; seed 5150's taught the
    # scale 0.997 where the wheels had 1.015, and 20-35 m without a marker then ended 0.36-0.7 m short.
    # The sightings that follow as the robot passes the marker settle the estimate, and judge the drive.
    alone, passed = _noisy_pass(0), _noisy_pass(8)
    assert abs(passed - 1.0) < (alone - 1.0) / 3


def test_odometry_taken_back_after_a_stall_teaches_the_scale_nothing():
    # The base counted 0.3 m while the robot stood stuck; the brain took it back. The sighting that
    # ends the drive agrees with the taken-back estimate: the wheels are as the drives taught.
    loc = _taught()
    for _ in range(60):
        feed(loc, 0, 10, 10.0)
    held = loc.pose
    for _ in range(3):
        feed(loc, 0, 10, 10.5)
    loc.take_back(held.x, held.y)
    loc.recalibrate(Detection(7, 1.0, 0.0, 0.0), REGISTRY, 11.0)
    for _ in range(20):
        feed(loc, 0, -10, 13.0)
    assert abs(loc.odometry_scale - 1.0) < 0.002


def test_a_lesson_far_off_what_the_drives_taught_is_not_taught():
    loc = _taught()
    for _ in range(60):
        feed(loc, 0, 10, 10.0)  # 6 m reported, 7 m true: a bump, a wheel off the floor
    loc.recalibrate(Detection(7, 0.3, 0.0, 0.0), REGISTRY, 10.0)
    assert abs(loc.odometry_scale - 1.0) < 0.002


def test_a_gap_s_guess_moves_the_estimate_until_the_next_packet_takes_it_back():
    loc = Localiser(Pose(0.0, 0.0, 0.0))
    feed(loc, 0, 0, 0.0)
    sigma = loc.uncertainty.position_m
    loc.coast(0.2)
    loc.coast(0.5)  # each guess replaces the last
    assert (loc.pose.x, loc.pose.y) == pytest.approx((0.5, 0.0))
    assert loc.coasted_m == pytest.approx(0.5)
    assert loc.uncertainty.position_m == pytest.approx(sigma + 0.5)
    feed(loc, 0, 60, 0.6)  # the odometer: 0.6 m driven in all
    assert (loc.pose.x, loc.pose.y) == pytest.approx((0.6, 0.0))
    assert loc.coasted_m == 0.0
    assert loc.uncertainty.position_m < sigma + 0.5
