"""Every figure of the base (SPEC §2) as one frozen, validated configuration, and its speed model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from rdbot.base.pins import Pinout
from rdbot.protocol import NO_ECHO_CM, OBSTACLE_STOP_CM, SIDE_STOP_CM
from rdbot.settings import from_settings


def _check(ok: bool, name: str, expected: str, value: object) -> None:
    if not ok:
        raise ValueError(f"base setting {name} must be {expected}, got {value!r}")


@dataclass(frozen=True, slots=True)
class BaseConfig:
    """The base controller's figures; defaults are the first deployment's firmware (SPEC §2).

    Speeds are PWM duty 0..255; distances whole cm as the ultrasonic driver reports them; times in
    seconds. The odometry estimate uses `wheel_speed_mps`: 0 up to `dead_pwm`, then linear up to
    `full_speed_mps` at PWM 255 (the simulator's motors are calibrated to the same model).
    """

    cruise_pwm: int = 180
    inner_pwm: int = 130  # the inner wheel when steering, at cruise; scaled for other speeds
    pivot_pwm: int = 180
    ramp_step_pwm: int = 6
    ramp_period_s: float = 0.012
    telemetry_period_s: float = 0.05
    sensor_max_cm: int = NO_ECHO_CM
    front_stop_cm: int = OBSTACLE_STOP_CM
    back_stop_cm: int = 15
    side_stop_cm: int = SIDE_STOP_CM  # a side this close while driving: stop (a graze the front cannot see)
    intersection_cm: int = 50
    wall_close_cm: int = 15
    centered_cm: int = 4
    centering_period_s: float = 0.05  # the side sensors' rate: the centering law runs at 20 Hz
    centering_kp: float = 0.6  # PWM of steering per cm of L-R
    centering_kd: float = 1.5  # PWM of steering per cm/s of change of L-R
    rate_smoothing: float = 0.3  # weight of each new d(L-R)/dt sample in its running estimate
    turn_damping: float = 6.0  # PWM of steering per °/s of turn measured at intersections
    integral_time_s: float = 4.0  # the integral term repeats the proportional one in this time
    integral_share: float = 0.6  # the integral term's bound, as a share of the steering authority
    gyro_lsb_per_dps: float = 131.0
    calibration_samples: int = 500
    gyro_dead_band_dps: float = 1.0
    servo_locked_deg: int = 0
    servo_unlocked_deg: int = 90
    watchdog_s: float = 3.0
    event_repeats: int = 3
    full_speed_mps: float = 0.45
    dead_pwm: int = 30
    max_pivot_deg: int = 360
    battery_divider_ratio: float = 3.0  # battery volts per volt at the battery_sense pin (A1)
    battery_empty_v: float = 6.6  # 0 %: a 2S pack at 3.3 V a cell
    battery_full_v: float = 8.4  # 100 %: 4.2 V a cell
    battery_floor_v: float = 0.1  # below this at the pin: no divider fitted, the charge is unknown
    pins: Pinout = field(default_factory=Pinout)

    def __post_init__(self) -> None:
        for name in ("cruise_pwm", "inner_pwm", "pivot_pwm", "ramp_step_pwm"):
            value = getattr(self, name)
            _check(1 <= value <= 255, name, "a PWM in 1..255", value)
        _check(self.inner_pwm <= self.cruise_pwm, "inner_pwm", f"at most cruise_pwm ({self.cruise_pwm})",
               self.inner_pwm)
        _check(0 <= self.dead_pwm < 255, "dead_pwm", "a PWM in 0..254", self.dead_pwm)
        for name in ("ramp_period_s", "telemetry_period_s", "watchdog_s", "gyro_lsb_per_dps",
                     "full_speed_mps", "centering_period_s", "integral_time_s"):
            value = getattr(self, name)
            _check(value > 0, name, "a positive number", value)
        for name in ("gyro_dead_band_dps", "centering_kp", "centering_kd", "turn_damping"):
            value = getattr(self, name)
            _check(value >= 0, name, "0 or more", value)
        _check(self.battery_divider_ratio >= 1, "battery_divider_ratio", "1 or more (a divider)",
               self.battery_divider_ratio)
        _check(0 < self.battery_empty_v < self.battery_full_v, "battery_empty_v",
               f"positive and below battery_full_v ({self.battery_full_v})", self.battery_empty_v)
        _check(0 <= self.battery_floor_v < 5, "battery_floor_v", "in [0, 5) V (the ADC reference)",
               self.battery_floor_v)
        _check(0 < self.rate_smoothing <= 1, "rate_smoothing", "in (0, 1]", self.rate_smoothing)
        _check(0 <= self.integral_share <= 1, "integral_share", "in [0, 1]", self.integral_share)
        for name in ("sensor_max_cm", "front_stop_cm", "back_stop_cm", "side_stop_cm", "intersection_cm",
                     "wall_close_cm", "centered_cm"):
            value = getattr(self, name)
            _check(0 <= value <= 255, name, "a distance in 0..255 cm", value)
        for name in ("servo_locked_deg", "servo_unlocked_deg"):
            value = getattr(self, name)
            _check(0 <= value <= 180, name, "an angle in 0..180", value)
        for name in ("calibration_samples", "event_repeats", "max_pivot_deg"):
            value = getattr(self, name)
            _check(value >= 1, name, "1 or more", value)

    @classmethod
    def from_settings(cls, settings: Mapping[str, Any]) -> BaseConfig:
        """The defaults with a site's [base] table applied (its [base.pins] sub-table sets `pins`)."""
        return from_settings(cls, settings, "base")

    def wheel_speed_mps(self, signed_pwm: int) -> float:
        """Ground speed of a wheel driven at `signed_pwm` (negative backwards), by the calibrated model."""
        duty = abs(signed_pwm)
        if duty <= self.dead_pwm:
            return 0.0
        speed = self.full_speed_mps * (duty - self.dead_pwm) / (255 - self.dead_pwm)
        return speed if signed_pwm > 0 else -speed
