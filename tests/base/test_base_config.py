"""Configuration from a site's [base] table, the pinout table, and the values drivers hand in."""

from __future__ import annotations

import pytest

from rdbot.base import BaseConfig, Pinout, Readings, WheelDrive


def fields_of(value, names: dict) -> dict:
    return {name: getattr(value, name) for name in names}


FIGURES = {
    "cruise_pwm": 180, "inner_pwm": 130, "ramp_step_pwm": 6, "ramp_period_s": 0.012,
    "telemetry_period_s": 0.05, "sensor_max_cm": 200, "front_stop_cm": 20, "back_stop_cm": 15,
    "side_stop_cm": 6, "intersection_cm": 50, "wall_close_cm": 15, "centered_cm": 4, "gyro_lsb_per_dps": 131,
    "calibration_samples": 500, "gyro_dead_band_dps": 1.0, "servo_locked_deg": 0, "servo_unlocked_deg": 90,
    "watchdog_s": 3.0, "event_repeats": 3, "full_speed_mps": 0.45,
}


def test_defaults_are_the_first_deployments_figures():
    assert fields_of(BaseConfig(), FIGURES) == FIGURES


def test_from_settings_overrides_figures_and_pins():
    cfg = BaseConfig.from_settings({"cruise_pwm": 200, "watchdog_s": 2, "pins": {"servo": 2}})
    assert cfg.cruise_pwm == 200
    assert cfg.watchdog_s == 2.0 and isinstance(cfg.watchdog_s, float)
    assert cfg.pins.servo == 2
    assert cfg.pins.motor_left_dir == 12


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"cruise_pmw": 200}, "unknown setting 'base.cruise_pmw'"),
        ({"cruise_pwm": "fast"}, "setting 'base.cruise_pwm' must be an integer, got 'fast'"),
        ({"cruise_pwm": 180.5}, "must be an integer"),
        ({"watchdog_s": True}, "setting 'base.watchdog_s' must be a number"),
        ({"inner_pwm": 200}, "inner_pwm must be at most cruise_pwm (180)"),
        ({"watchdog_s": 0}, "watchdog_s must be a positive number"),
        ({"pins": {"sevo": 2}}, "unknown setting 'base.pins.sevo'"),
        ({"pins": {"keypad_rows": [1, "x", 3, 4]}}, "setting 'base.pins.keypad_rows[1]' must be an integer"),
        ({"pins": 3}, "settings table [base.pins] must be a table"),
    ],
)
def test_bad_settings_say_which_key_and_what_was_expected(settings, message):
    with pytest.raises(ValueError) as caught:
        BaseConfig.from_settings(settings)
    assert message in str(caught.value)


def test_unknown_setting_lists_the_accepted_keys():
    with pytest.raises(ValueError, match="accepts cruise_pwm, inner_pwm"):
        BaseConfig.from_settings({"speed": 1})


SEED_PINS = {
    "motor_left_dir": 12, "motor_right_dir": 13, "motor_left_pwm": 3, "motor_right_pwm": 11,
    "motor_left_brake": 9, "motor_right_brake": 8, "ultrasonic_left": 4, "ultrasonic_right": 5,
    "ultrasonic_front": 6, "ultrasonic_back": 7, "servo": 10, "payload_button": "A0",
    "lcd_i2c_address": 0x27, "imu_i2c_address": 0x68, "sd_cs": 4, "sd_mosi": 23, "sd_sck": 18,
    "sd_miso": 19, "uart_tx": 17, "uart_rx": 16, "keypad_rows": (32, 33, 15, 26),
    "keypad_cols": (27, 14, 12, 13),
}


def test_pinout_is_the_seeds_table():
    assert fields_of(Pinout(), SEED_PINS) == SEED_PINS


def test_pinout_rejects_one_pin_wired_twice_on_the_same_controller():
    with pytest.raises(ValueError, match="Arduino pin 5 is wired to both ultrasonic_right and servo"):
        Pinout.from_settings({"servo": 5})
    with pytest.raises(ValueError, match="ESP32 pin 16 is wired to both uart_rx and keypad_rows"):
        Pinout.from_settings({"keypad_rows": [16, 33, 15, 26]})
    assert Pinout.from_settings({"sd_cs": 5}).sd_cs == 5  # the same number on the other controller is fine


@pytest.mark.parametrize(
    ("fields", "name"),
    [
        ({"left_cm": 256}, "left_cm"),
        ({"front_cm": -1}, "front_cm"),
        ({"gyro_z_raw": 40000}, "gyro_z_raw"),
        ({"button": 1}, "button"),
        ({"battery_pct": 101}, "battery_pct"),
        ({"back_cm": 3.5}, "back_cm"),
    ],
)
def test_readings_out_of_range_name_the_field(fields, name):
    values = {"left_cm": 1, "right_cm": 1, "front_cm": 1, "back_cm": 1} | fields
    with pytest.raises(ValueError, match=name):
        Readings(**values)


def test_wheel_drive_signed_pwm():
    assert WheelDrive(120, forward=False).signed_pwm == -120
    with pytest.raises(ValueError, match="pwm"):
        WheelDrive(300)


def test_the_battery_divider_reads_as_percent_and_no_divider_as_unknown():
    from rdbot.base.fixed import Fixed, battery_percent

    fixed = Fixed.of(BaseConfig())
    assert battery_percent(0, fixed) is None and battery_percent(20, fixed) is None  # < 0.1 V: nothing fitted
    assert battery_percent(440, fixed) == 0  # 2.15 V at the pin, 6.45 V: below empty
    assert battery_percent(573, fixed) == 100  # 2.80 V, 8.40 V: full
    assert battery_percent(1023, fixed) == 100
    middle = battery_percent(509, fixed)  # 2.487 V at the pin: 7.46 V, about half
    assert middle is not None and 45 <= middle <= 50
    values = [battery_percent(adc, fixed) or 0 for adc in range(21, 1024)]
    assert values == sorted(values), "more volts never read as less charge"
    with pytest.raises(ValueError, match="battery ADC reading must be 0..1023"):
        battery_percent(1024, fixed)
    with pytest.raises(ValueError, match="battery_empty_v"):
        BaseConfig(battery_empty_v=9.0)
    assert BaseConfig().pins.battery_sense == "A1"
