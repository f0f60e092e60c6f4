"""The wire's edge: telemetry of either form in, one SI value per packet out, lost packets accounted."""

import math

import pytest

from rdbot.protocol import CheckedTelemetry, Event, Form, Telemetry
from rdbot.protocol.sensed import NO_ECHO_M, TelemetryEdge

PERIOD = 0.05


def seed(delta_cm=0, imu=0, **fields):
    values = {"left": 50, "right": 60, "front": 200, "back": 35, "button": 1, "event": Event.NONE,
              "battery": 87} | fields
    return Telemetry(values["left"], values["right"], values["front"], values["back"], imu, values["button"],
                     values["event"], delta_cm, values["battery"])


def checked(odometer_cm, imu=0):
    return CheckedTelemetry(50, 60, 200, 35, imu, 1, Event.NONE, odometer_cm % 256, 87)


def feed(edge, packets, start=0.0, skip=()):
    """Each packet at its 20 Hz time, those whose index is in `skip` lost on the line (bytes dropped)."""
    out = []
    for i, packet in enumerate(packets):
        data = packet.to_bytes()
        out += edge.feed(data[:5] if i in skip else data, start + i * PERIOD)
    return out


def test_a_packet_becomes_metres_radians_and_a_battery_fraction():
    edge = TelemetryEdge()
    first, second = feed(edge, [seed(imu=10), seed(delta_cm=4, imu=16, battery=255)])
    assert (first.left, first.right, first.front, first.back) == (0.5, 0.6, NO_ECHO_M, 0.35)
    assert first.turn == 0.0 and first.delta == 0.0 and first.battery == 0.87 and first.button is True
    assert second.turn == pytest.approx(math.radians(6)) and second.delta == pytest.approx(0.04)
    assert second.battery is None and second.battery_pct is None and first.battery_pct == 87
    assert first.ranges_cm == {"left": 50, "right": 60, "front": 200, "back": 35}


def test_the_heading_is_unwrapped_across_the_int16_wrap():
    edge = TelemetryEdge()
    out = feed(edge, [seed(imu=32760), seed(imu=-32766), seed(imu=-32760)])
    assert [round(math.degrees(s.heading)) for s in out] == [0, 10, 16]


def test_checked_packets_lost_on_the_line_lose_no_distance():
    edge = TelemetryEdge()
    odometer = [250 + 3 * i for i in range(12)]  # wraps past 255
    out = feed(edge, [checked(o) for o in odometer], skip={4, 5, 6, 9})
    assert out[0].delta == 0.0  # the first checked packet only sets the reference
    assert sum(s.delta for s in out) == pytest.approx((odometer[-1] - odometer[0]) / 100)
    gap = out[4]  # the packet after the three lost ones
    assert (gap.lost, gap.recovered, gap.form) == (3, True, Form.CHECKED) and gap.delta == pytest.approx(0.12)


def test_seed_packets_lost_lose_their_delta_and_say_so():
    edge = TelemetryEdge()
    out = feed(edge, [seed(delta_cm=3) for _ in range(8)], skip={3, 4})
    assert [(s.lost, s.recovered) for s in out] == [(0, True)] * 3 + [(2, False)] + [(0, True)] * 2
    assert sum(s.delta for s in out) == pytest.approx(0.18)  # 6 deltas of 3 cm: the 2 lost are gone


def test_a_checked_packet_after_a_seed_one_only_sets_the_reference():
    edge = TelemetryEdge()
    out = feed(edge, [checked(10), checked(13), seed(delta_cm=3), checked(200), checked(203)])
    assert [round(s.delta * 100) for s in out] == [0, 3, 3, 0, 3]


def test_a_false_frame_moving_further_than_the_robot_can_is_dropped_and_counted():
    edge = TelemetryEdge()
    out = feed(edge, [checked(10), checked(12), checked(90), checked(14), checked(16)])
    assert [round(s.delta * 100) for s in out] == [0, 2, 2, 2] and edge.implausible == 1
    turned = feed(edge, [checked(16, imu=0), checked(16, imu=170), checked(16, imu=3)], start=1.0)
    assert [round(math.degrees(s.turn)) for s in turned] == [0, 3] and edge.implausible == 2


def test_readings_that_truly_jumped_are_taken_as_a_new_reference_after_three():
    edge = TelemetryEdge()
    out = feed(edge, [checked(100, imu=40), *[checked(0, imu=0)] * 5])  # the base restarted: 0 again
    assert [(round(s.delta * 100), round(math.degrees(s.turn))) for s in out] == [(0, 0), (0, 0), (0, 0)]
    assert edge.implausible == 3


def test_after_a_cut_the_distance_the_time_allows_is_taken():
    edge = TelemetryEdge()
    before = feed(edge, [checked(0), checked(2)])
    after = feed(edge, [checked(92), checked(94)], start=3.1)  # 3 s of silence: the base drove 90 cm
    assert [round(s.delta * 100) for s in before + after] == [0, 2, 90, 2] and edge.implausible == 0
