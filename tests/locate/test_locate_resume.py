"""A resumed estimate: the base's counters' wrap arithmetic, the saved counters, and `Localiser.reconcile`."""

from __future__ import annotations

import math

import pytest

from rdbot.geometry import Pose
from rdbot.locate import Localiser, LocaliserConfig, SavedPose
from rdbot.protocol.sensed import ODOMETER_SPAN_M, odometer_step_m, yaw_step

CONFIG = LocaliserConfig()


@pytest.mark.parametrize(("before_deg", "after_deg", "turn_deg"), [
    (10, 40, 30),
    (40, 10, -30),
    (170, -170, 20),  # across ±180: the short way
    (-90, 270, 0),  # a whole turn apart reads as none
    (32767, -32768, 1),  # across the int16 wrap, which is not a whole number of turns
    (32760, -32760, 16),
    (0, 180, 180),
])
def test_the_yaw_step_is_the_turn_the_short_way_across_both_wraps(before_deg, after_deg, turn_deg):
    turn = yaw_step(math.radians(before_deg), math.radians(after_deg))
    assert math.isclose(abs(math.degrees(turn)), abs(turn_deg), abs_tol=1e-9)
    if abs(turn_deg) < 180:
        assert math.isclose(math.degrees(turn), turn_deg, abs_tol=1e-9)


@pytest.mark.parametrize(("before_cm", "after_cm", "step_cm"), [
    (10, 40, 30), (40, 10, -30), (250, 5, 11), (5, 250, -11), (0, 127, 127), (0, 129, -127),
])
def test_the_odometer_step_is_signed_modulo_256_cm(before_cm, after_cm, step_cm):
    assert math.isclose(odometer_step_m(before_cm / 100, after_cm / 100), step_cm / 100, abs_tol=1e-9)
    assert ODOMETER_SPAN_M == 2.56


def test_a_saved_pose_of_before_the_counters_has_them_unknown():
    old = {"x": 1.0, "y": 2.0, "theta": 0.5, "position_m": 0.2, "heading": 0.1}
    assert SavedPose.from_data(old) == SavedPose(Pose(1.0, 2.0, 0.5), 0.2, 0.1, None, None)
    counted = SavedPose(Pose(1.0, 2.0, 0.5), 0.2, 0.1, 3.0, 1.25)
    assert SavedPose.from_data(counted.as_data()) == counted
    with pytest.raises(ValueError, match="'base_yaw' must be a finite number, got inf"):
        SavedPose.from_data({**old, "base_yaw": math.inf})


def _resumed() -> Localiser:
    return Localiser.resumed(SavedPose(Pose(2.0, 3.0, 0.0), 0.1, math.radians(2.0)), CONFIG)


def test_reconcile_turns_and_drives_at_the_midway_heading():
    loc = _resumed()
    pose = loc.reconcile(math.pi / 2, 1.0)
    assert math.isclose(pose.theta, math.pi / 2)
    assert math.isclose(pose.x, 2.0 + math.cos(math.pi / 4))
    assert math.isclose(pose.y, 3.0 + math.sin(math.pi / 4))


def test_reconcile_replaces_the_restart_allowances_by_the_odometry_errors():
    before = _resumed().uncertainty
    loc = _resumed()
    loc.reconcile(math.radians(30.0), 0.5)
    after = loc.uncertainty
    assert math.isclose(before.heading, math.radians(2.0) + CONFIG.restart_heading)
    assert math.isclose(after.heading, math.radians(2.0 + 1.0) + CONFIG.heading_per_rad * math.radians(30.0))
    assert math.isclose(after.position_m, 0.1 + CONFIG.position_per_m * 0.5 + 0.01)
    assert after.position_m < before.position_m and after.heading < before.heading


def test_reconcile_without_the_distance_keeps_the_position_allowance():
    before = _resumed().uncertainty
    loc = _resumed()
    pose = loc.reconcile(math.radians(-45.0), None)
    assert (pose.x, pose.y) == (2.0, 3.0) and math.isclose(pose.theta, math.radians(-45.0))
    assert math.isclose(loc.uncertainty.position_m, before.position_m)
    assert loc.uncertainty.heading < before.heading


def test_the_allowances_are_replaced_once_only():
    loc = _resumed()
    loc.reconcile(0.0, 0.0)
    once = loc.uncertainty
    loc.reconcile(0.0, 0.0)
    assert loc.uncertainty.position_m >= once.position_m > 0 and loc.uncertainty.heading >= once.heading > 0
