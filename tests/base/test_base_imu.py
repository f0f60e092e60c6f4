"""The gyro: start-up bias calibration (motion refused until done) and the 1 °/s dead band."""

from __future__ import annotations

import numpy as np

from rdbot.base import BaseConfig, BaseMode
from rdbot.protocol import Action

BIAS = 300


def calibrate_with_bias(make_rig, samples=None):
    rig = make_rig()
    rig.set(gyro_z_raw=BIAS)
    if samples is None:
        rig.calibrate()
    else:
        for raw in samples:
            rig.set(gyro_z_raw=int(raw))
            rig.tick()
    return rig


def test_motion_is_refused_until_calibrated_but_telemetry_flows(make_rig):
    rig = make_rig()
    rig.run(100)
    assert rig.controller.mode is BaseMode.CALIBRATING
    rig.send(Action.FWD)
    rig.run(300)
    assert rig.wheels == (0, 0)
    assert rig.controller.stats.refused == 1
    assert len(rig.packets) == 8
    rig.run(100)  # 500 samples at 1 ms
    assert rig.controller.calibrated
    rig.send(Action.FWD)
    rig.run(100)
    assert rig.wheels[0] > 0


def test_calibration_removes_the_bias(make_rig):
    rig = calibrate_with_bias(make_rig)
    assert rig.controller.gyro_bias_raw == BIAS
    rig.run(5000)  # still, with the same bias
    assert rig.controller.yaw_deg == 0
    rig.set(gyro_z_raw=BIAS + 131 * 10)  # 10 °/s clockwise
    rig.run(1000)
    assert abs(rig.controller.yaw_deg - 10) < 1e-9
    assert rig.packets[-1][1].imu_deg == 10


def test_calibration_averages_noisy_samples(make_rig):
    samples = np.random.default_rng(4).normal(BIAS, 40, 500).round()
    rig = calibrate_with_bias(make_rig, samples)
    assert rig.controller.calibrated
    assert rig.controller.gyro_bias_raw == samples.mean()


def test_dead_band_ignores_rates_under_1_deg_per_s(make_rig):
    rig = calibrate_with_bias(make_rig)
    rig.set(gyro_z_raw=BIAS - 118)  # 0.9 °/s counter-clockwise
    rig.run(2000)
    assert rig.controller.yaw_deg == 0
    rig.set(gyro_z_raw=BIAS - 262)  # 2 °/s counter-clockwise
    rig.run(2000)
    assert abs(rig.controller.yaw_deg + 4) < 1e-9


def test_calibration_length_is_configurable(make_rig):
    rig = make_rig(BaseConfig(calibration_samples=20))
    rig.run(20)
    assert rig.controller.calibrated


def test_a_tick_given_the_gyro_s_samples_integrates_each_as_a_tick_per_sample_would(make_rig):
    """The event-stepped simulator ticks the base once a span and hands it the span's 5 ms gyro
    samples (an IMU's FIFO): its yaw must be the one a base ticking every 5 ms gets, dead band and all,
    where one reading held over the span (their rounded mean) comes out differently."""
    rates = np.random.default_rng(9).normal(BIAS + 131, 131, 40).round().astype(int)  # about 1 °/s
    every, fifo, held = (calibrate_with_bias(make_rig) for _ in range(3))
    start = every.ms
    for raw in rates:
        every.set(gyro_z_raw=int(raw))
        every.run(5)
    samples = [((start + 5 * (i + 1)) / 1000, int(raw)) for i, raw in enumerate(rates)]
    for rig in (fifo, held):
        rig.ms = start + 5 * len(rates)
        rig.set(gyro_z_raw=round(rates.mean()))
    fifo.controller.tick(fifo.now, b"", fifo.readings, samples)
    held.tick()
    assert every.controller.yaw_deg != 0
    assert fifo.controller.yaw_deg == every.controller.yaw_deg
    assert held.controller.yaw_deg != every.controller.yaw_deg
