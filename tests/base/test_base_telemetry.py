"""Telemetry: 20 Hz, valid CRC, sensor and battery fields, the yaw, and the odometry estimate."""

from __future__ import annotations

import pytest

from rdbot.base import BaseConfig
from rdbot.protocol import Action, crc8


def test_telemetry_every_50_ms(rig):
    start = len(rig.packets)
    rig.run(2000)
    times = [ms for ms, _ in rig.packets[start:]]
    assert len(times) == 40
    assert {b - a for a, b in zip(times, times[1:], strict=False)} == {50}


@pytest.mark.parametrize("step_ms", [5, 7, 10, 30])
def test_telemetry_is_20_hz_whatever_the_tick(make_rig, step_ms):
    rig = make_rig(step_ms=step_ms)
    rig.run(3000)
    times = [ms for ms, _ in rig.packets]
    assert len(times) == 60  # one packet per 50 ms period, none skipped, none doubled
    assert all(t // 50 == i for i, t in enumerate(times)) or step_ms == 30


def test_every_packet_carries_a_valid_crc(rig):
    rig.send(Action.FWD)
    rig.run(1000)
    raw = [out.tx for _, out in rig.history if out.tx]
    assert raw and all(len(b) == 12 and b[0] == 0xBB and crc8(b[:11]) == b[11] for b in raw)


def test_sensor_button_and_battery_fields(rig):
    rig.set(left_cm=31, right_cm=47, front_cm=255, back_cm=3, button=False, battery_pct=None)
    rig.run(100)
    packet = rig.packets[-1][1]
    assert (packet.left, packet.right, packet.front, packet.back) == (31, 47, 200, 3)  # no echo: 200
    assert packet.button == 0
    assert packet.battery == 255
    rig.set(battery_pct=76, button=True)
    rig.run(100)
    assert (rig.packets[-1][1].battery, rig.packets[-1][1].button) == (76, 1)


def test_yaw_is_whole_degrees_wrapped_to_int16(make_rig):
    rig = make_rig(BaseConfig(gyro_lsb_per_dps=1.0))
    rig.calibrate()
    rig.set(gyro_z_raw=30_000)  # 30,000 °/s with this scale
    rig.run(1501)
    assert rig.packets[-1][0] == rig.ms - 1  # the last tick sent a packet
    yaw = rig.controller.yaw_deg
    assert yaw > 32767
    packet = rig.packets[-1][1]
    assert packet.imu_deg == round(yaw) - 65536


def distance_cm(rig, config: BaseConfig) -> float:
    """The distance the model says the commanded wheels covered, integrated from the rig's history."""
    total = 0.0
    for (t0, out), (t1, _) in zip(rig.history, rig.history[1:], strict=False):
        speed = (config.wheel_speed_mps(out.left.signed_pwm) + config.wheel_speed_mps(out.right.signed_pwm))
        total += speed / 2 * (t1 - t0) / 1000 * 100
    return total


def reported_cm(rig) -> int:
    return sum(p.delta_cm for _, p in rig.packets)


@pytest.mark.parametrize("pwm", [40, 180, 255])
def test_odometry_carries_the_remainder_so_small_steps_sum_exactly(rig, pwm):
    rig.send(Action.FWD, pwm)
    rig.run(2500)
    rig.send(Action.STOP)
    rig.run(200)
    expected = distance_cm(rig, rig.config)
    assert expected > 1
    assert 0 <= expected - reported_cm(rig) < 1  # only the sub-cm remainder is still held back
    if pwm == 40:  # under 1 cm per packet: rounding each packet would report nothing
        assert max(p.delta_cm for _, p in rig.packets) == 1


def test_odometry_is_negative_backwards_and_zero_in_a_pivot(rig):
    rig.send(Action.BACK)
    rig.run(1000)
    rig.send(Action.STOP)
    rig.run(100)
    backwards = reported_cm(rig)
    assert backwards < -20
    assert -1 < distance_cm(rig, rig.config) - backwards <= 0
    rig.send(Action.RIGHT, 0)
    rig.run(2000)
    assert reported_cm(rig) == backwards


def test_odometry_beyond_a_packets_range_is_carried_not_lost(make_rig):
    rig = make_rig(BaseConfig(watchdog_s=100.0))
    rig.calibrate()
    rig.send(Action.FWD, 255)
    rig.run(1000)
    rig.ms += 6000  # a stalled loop: 6 s pass between two ticks
    rig.tick()
    assert rig.packets[-1][1].delta_cm == 127
    rig.send(Action.STOP)
    rig.run(500)
    assert 0 <= distance_cm(rig, rig.config) - reported_cm(rig) < 1


def test_speed_model_is_linear_above_the_dead_pwm():
    cfg = BaseConfig()
    assert cfg.wheel_speed_mps(255) == pytest.approx(0.45)
    assert cfg.wheel_speed_mps(-255) == pytest.approx(-0.45)
    assert cfg.wheel_speed_mps(cfg.dead_pwm) == 0.0
    mid = (255 + cfg.dead_pwm) / 2
    assert cfg.wheel_speed_mps(round(mid)) == pytest.approx(0.225, abs=0.002)
