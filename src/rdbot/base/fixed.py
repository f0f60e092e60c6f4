"""The base's figures in the firmware's integer units: what the Python base computes with, as the Uno does.

The Uno has no floating-point unit, so the firmware (firmware/base/core/config.h) works in whole
numbers: times in microseconds, coefficients in thousandths ("_m"), the gyro in raw LSB summed
over the calibration samples. `Fixed.of(config)` turns a `BaseConfig` into those integers; the
Python base computes with them, every division rounding down (`//`), so it and the firmware give
the same bytes and the same wheel outputs tick by tick (tests/firmware checks both).

Units: the yaw is integrated in `gyro_dps` × µs (`yaw_degree` of them make one degree); the
odometry in (left + right wheel speed, µm/s) × µs (`odometry_cm` of them make one centimetre).
"""

from __future__ import annotations

from dataclasses import dataclass

from rdbot.base.config import BaseConfig


def _us(seconds: float) -> int:
    return round(seconds * 1_000_000)


def _milli(value: float) -> int:
    return round(value * 1000)


@dataclass(frozen=True, slots=True)
class Fixed:
    """A `BaseConfig`'s figures as the firmware's integers (names as firmware/base/core/config.h's)."""

    ramp_period_us: int
    telemetry_period_us: int
    centering_period_us: int
    centering_kp_m: int
    centering_kd_m: int
    rate_smoothing_m: int
    turn_damping_m: int
    integral_time_us: int
    integral_share_m: int
    gyro_dps: int  # one °/s: raw LSB per °/s × calibration samples
    gyro_dead_band: int
    yaw_degree: int
    watchdog_us: int
    full_speed_um_s: int
    odometry_cm: int
    wheel_um_s: tuple[int, ...]  # ground speed by signed PWM, index PWM + 255
    battery_divider_m: int
    battery_empty_mv: int
    battery_full_mv: int
    battery_floor_mv: int
    adc_reference_mv: int

    @classmethod
    def of(cls, cfg: BaseConfig) -> Fixed:
        """The integers of `cfg`."""
        gyro_dps = round(cfg.gyro_lsb_per_dps * cfg.calibration_samples)
        full = _us(cfg.full_speed_mps)  # m/s -> µm/s
        span = 255 - cfg.dead_pwm

        def speed(pwm: int) -> int:
            duty = abs(pwm)
            value = full * (duty - cfg.dead_pwm) // span if duty > cfg.dead_pwm else 0
            return value if pwm > 0 else -value

        return cls(
            ramp_period_us=_us(cfg.ramp_period_s),
            telemetry_period_us=_us(cfg.telemetry_period_s),
            centering_period_us=_us(cfg.centering_period_s),
            centering_kp_m=_milli(cfg.centering_kp),
            centering_kd_m=_milli(cfg.centering_kd),
            rate_smoothing_m=_milli(cfg.rate_smoothing),
            turn_damping_m=_milli(cfg.turn_damping),
            integral_time_us=_us(cfg.integral_time_s),
            integral_share_m=_milli(cfg.integral_share),
            gyro_dps=gyro_dps,
            gyro_dead_band=round(cfg.gyro_dead_band_dps * gyro_dps),
            yaw_degree=gyro_dps * 1_000_000,
            watchdog_us=_us(cfg.watchdog_s),
            full_speed_um_s=full,
            odometry_cm=2 * 10_000 * 1_000_000,
            wheel_um_s=tuple(speed(pwm) for pwm in range(-255, 256)),
            battery_divider_m=_milli(cfg.battery_divider_ratio),
            battery_empty_mv=_milli(cfg.battery_empty_v),
            battery_full_mv=_milli(cfg.battery_full_v),
            battery_floor_mv=_milli(cfg.battery_floor_v),
            adc_reference_mv=5000,
        )


def battery_percent(adc: int, fixed: Fixed) -> int | None:
    """Charge in percent from the 10-bit ADC reading of the divider on `battery_sense` (A1), as the
    firmware computes it; None (255 on the wire) when the pin reads below the floor: no divider fitted."""
    if not 0 <= adc <= 1023:
        raise ValueError(f"battery ADC reading must be 0..1023 (10 bits), got {adc!r}; fix the driver")
    pin_mv = adc * fixed.adc_reference_mv // 1023
    if pin_mv < fixed.battery_floor_mv:
        return None
    battery_mv = pin_mv * fixed.battery_divider_m // 1000
    if battery_mv <= fixed.battery_empty_mv:
        return 0
    span = fixed.battery_full_mv - fixed.battery_empty_mv
    return min(100, (battery_mv - fixed.battery_empty_mv) * 100 // span)
