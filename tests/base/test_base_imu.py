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
