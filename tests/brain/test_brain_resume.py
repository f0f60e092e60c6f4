"""What a resumed brain takes the base to have done unseen: its counters' differences, or nothing."""

from __future__ import annotations

import math

import pytest

from rdbot.brain.pose import unseen_motion
from rdbot.geometry import Pose
from rdbot.locate import SavedPose
from rdbot.protocol.packets import telemetry_bytes
from rdbot.protocol.sensed import Sensed, TelemetryEdge


def _first_packet(imu_deg: int, odometer_cm: int | None) -> Sensed:
    """A new brain's first packet, from the bytes: checked with an odometer, else the seed form."""
    checked = odometer_cm is not None
    data = telemetry_bytes(80, 80, 150, 150, imu_deg, 0, 0, odometer_cm or 0, 90, checked=checked)
    (packet,) = TelemetryEdge().feed(data, 0.0)
    return packet


def _saved(yaw_deg: float | None, odometer_m: float | None) -> SavedPose:
    yaw = None if yaw_deg is None else math.radians(yaw_deg)
    return SavedPose(Pose(1.0, 1.0, 0.0), 0.1, 0.05, yaw, odometer_m)


def test_the_turn_and_distance_are_the_counters_differences():
    turn, distance = unseen_motion(_saved(120.0, 2.50), _first_packet(195, 30))
    assert math.isclose(math.degrees(turn), 75.0) and math.isclose(distance, 0.36)  # 250 -> 30 cm: 36 cm on


def test_a_reversing_base_reads_a_negative_distance_across_the_wrap():
    turn, distance = unseen_motion(_saved(-400.0, 0.10), _first_packet(-398, 240))
    assert math.isclose(math.degrees(turn), 2.0) and math.isclose(distance, -0.26)


def test_the_seed_form_gives_the_turn_only():
    turn, distance = unseen_motion(_saved(10.0, None), _first_packet(-20, None))
    assert math.isclose(math.degrees(turn), -30.0) and distance is None


@pytest.mark.parametrize(("saved", "packet"), [
    (_saved(None, None), (40, 12)),  # a store of before: nothing to compare
    (_saved(300.0, 1.0), (15, None)),  # the seed form after the checked one: the base forgot its latch
    (_saved(300.0, 1.0), (0, 0)),  # counters fresh from the base's start
    (_saved(35.0, None), (0, None)),
])
def test_nothing_is_known_without_saved_counters_or_after_a_base_restart(saved, packet):
    assert unseen_motion(saved, _first_packet(*packet)) == (None, None)
