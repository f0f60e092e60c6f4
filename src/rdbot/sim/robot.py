"""The simulated robot's body: differential-drive motors with lag, gain mismatch, slip and brakes; battery.

Wheel speeds follow the PWM through the motor model the base's odometry assumes (0 up to
`dead_pwm`, then linear to `full_speed_mps` at 255) times each wheel's own gain error, with a
first-order lag (`motor_lag_s`, `brake_lag_s` when braking) and a slowly varying ground slip, so
dead reckoning drifts as on a real floor. Heading θ grows clockwise seen from above (SPEC §3):
a faster left wheel turns the robot clockwise. `Wheels` and `Battery` keep their figures and set
the inputs of the body state that `kernels.glide` integrates over each step or span.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rdbot.base.hal import WheelDrive
from rdbot.sim.kernels import layout
from rdbot.sim.noise import NoiseStream


@dataclass(frozen=True, slots=True)
class BodyParams:
    """Figures of the robot's body; defaults are the delivery robot's."""

    wheelbase_m: float = 0.30
    radius_m: float = 0.22
    full_speed_mps: float = 0.45
    dead_pwm: int = 30
    motor_lag_s: float = 0.15
    brake_lag_s: float = 0.04
    gain_error_std: float = 0.03  # each wheel's gain is 1 + N(0, this), drawn once per robot
    slip_std: float = 0.02  # fractional slip between wheel and floor, standard deviation
    slip_time_s: float = 0.5  # how fast the slip wanders (Ornstein-Uhlenbeck time constant)

    def __post_init__(self) -> None:
        for name in ("wheelbase_m", "radius_m", "full_speed_mps", "motor_lag_s", "brake_lag_s",
                     "slip_time_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"BodyParams.{name} must be positive, got {getattr(self, name)!r}")
        for name in ("gain_error_std", "slip_std"):
            if not 0 <= getattr(self, name) < 0.5:
                raise ValueError(f"BodyParams.{name} must be in [0, 0.5), got {getattr(self, name)!r}")
        if not 0 <= self.dead_pwm < 255:
            raise ValueError(f"BodyParams.dead_pwm must be a PWM in 0..254, got {self.dead_pwm!r}")


class Wheels:
    """Both drive wheels: what their drivers are told, and the speeds that gives (in the body `state`).

    `drive` sets the inputs of `kernels.glide.glide`, which integrates the wheels over a step or a span
    of any length (each wheel's speed an exponential toward its target).
    """

    __slots__ = ("params", "left_gain", "right_gain", "load", "_state", "_left", "_right")

    def __init__(self, params: BodyParams, noise: NoiseStream, state: np.ndarray) -> None:
        self.params = params
        self._state = state
        self.left_gain = 1.0 + params.gain_error_std * noise.normal()
        self.right_gain = 1.0 + params.gain_error_std * noise.normal()
        self.load = 0.0  # how hard the motors work, 0 (idle) .. 1 (both at full PWM), for the battery
        self._left = self._right = WheelDrive()
        state[layout.WHEELBASE] = params.wheelbase_m
        state[layout.SLIP_TIME], state[layout.SLIP_STD] = params.slip_time_s, params.slip_std
        self._lags()

    def drive(self, left: WheelDrive, right: WheelDrive) -> bool:
        """Set what the motor drivers are told until the next call; True if that changed anything."""
        if left is self._left and right is self._right:
            return False
        self._left, self._right = left, right
        self._state[layout.LEFT_TARGET] = self._target(left) * self.left_gain
        self._state[layout.RIGHT_TARGET] = self._target(right) * self.right_gain
        self.load = (left.pwm + right.pwm) / 510.0
        self._lags()
        return True

    def _target(self, wheel: WheelDrive) -> float:
        duty = wheel.pwm
        if wheel.brake or duty <= self.params.dead_pwm:
            return 0.0
        speed = self.params.full_speed_mps * (duty - self.params.dead_pwm) / (255 - self.params.dead_pwm)
        return speed if wheel.forward else -speed

    def _lags(self) -> None:
        state, p = self._state, self.params
        state[layout.LEFT_TAU] = p.brake_lag_s if self._left.brake else p.motor_lag_s
        state[layout.RIGHT_TAU] = p.brake_lag_s if self._right.brake else p.motor_lag_s

    @property
    def speeds(self) -> tuple[float, float]:
        """The wheels' true speeds over the floor before slip, m/s (left, right)."""
        return float(self._state[layout.LEFT_MPS]), float(self._state[layout.RIGHT_MPS])


@dataclass(frozen=True, slots=True)
class BatteryParams:
    """The battery: capacity, charge at the start, the power drawn idle and by the motors, and the charger's.

    The default charger (40 W) fills the 40 Wh battery in about an hour, some 1.6 % a minute while
    the robot stands idle; a scenario that must not wait that long sets a stronger one.
    """

    capacity_wh: float = 40.0
    start_pct: float = 100.0
    idle_w: float = 3.0
    motors_full_w: float = 24.0  # both motors at PWM 255
    charge_w: float = 40.0  # what the dock's charger feeds in while plugged in

    def __post_init__(self) -> None:
        if not self.capacity_wh > 0:
            raise ValueError(f"BatteryParams.capacity_wh must be positive, got {self.capacity_wh!r}")
        if not 0 <= self.start_pct <= 100:
            raise ValueError(f"BatteryParams.start_pct must be in 0..100, got {self.start_pct!r}")
        if not (self.idle_w >= 0 and self.motors_full_w >= 0):
            raise ValueError("BatteryParams.idle_w and motors_full_w must be 0 or more watts")
        if not self.charge_w > 0:
            raise ValueError(f"BatteryParams.charge_w must be positive watts, got {self.charge_w!r}")


class Battery:
    """Charge that drains with time and motor use and fills on the charger (in the body `state`)."""

    __slots__ = ("params", "_state")

    def __init__(self, params: BatteryParams, state: np.ndarray) -> None:
        self.params = params
        self._state = state
        state[layout.CAPACITY] = params.capacity_wh
        state[layout.ENERGY] = params.capacity_wh * params.start_pct / 100.0
        self.draw(0.0, False)

    def draw(self, load: float, plugged_in: bool) -> None:
        """From now on the motors work at load 0..1 and the charger is plugged in or not."""
        p = self.params
        watts = p.idle_w + p.motors_full_w * load
        if plugged_in:
            watts -= p.charge_w
        self._state[layout.WATTS] = watts

    @property
    def percent(self) -> float:
        """Charge left, percent of capacity."""
        return 100.0 * self._state.item(layout.ENERGY) / self.params.capacity_wh
