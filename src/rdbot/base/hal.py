"""The base's hardware interfaces: sensor and actuator values, the Protocols pins or a simulator implement."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from rdbot.protocol import Link
from rdbot.unchecked import unchecked

LCD_WIDTH = 16


def _check_int(name: str, value: object, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{name} must be an integer in {low}..{high}, got {value!r}; fix the driver")


@dataclass(frozen=True, slots=True)
class Readings:
    """One sample of every sensor, in the units their drivers report.

    Distances are whole cm 0..255 (200 = no echo); `gyro_z_raw` is the MPU6050's int16 gyro Z
    (131 LSB per °/s, positive = clockwise seen from above); `button` is True while the tray sits
    on the payload button; `battery_pct` is 0..100, None when the gauge does not know.
    """

    left_cm: int
    right_cm: int
    front_cm: int
    back_cm: int
    gyro_z_raw: int = 0
    button: bool = False
    battery_pct: int | None = None

    def __post_init__(self) -> None:
        for name in ("left_cm", "right_cm", "front_cm", "back_cm"):
            _check_int(name, getattr(self, name), 0, 255)
        _check_int("gyro_z_raw", self.gyro_z_raw, -32768, 32767)
        if not isinstance(self.button, bool):
            raise ValueError(f"button must be True (tray present) or False, got {self.button!r}")
        if self.battery_pct is not None:
            _check_int("battery_pct", self.battery_pct, 0, 100)


trusted_readings: Callable[[int, int, int, int, int, bool, int | None], Readings] = unchecked(Readings)
"""`trusted_readings(left_cm, right_cm, front_cm, back_cm, gyro_z_raw, button, battery_pct)`: a `Readings`
from values our own code guarantees in range (the simulator's), skipping the checks, at the cost of
one call. Drivers of real hardware build `Readings(...)`, which validates every field."""


@dataclass(frozen=True, slots=True)
class WheelDrive:
    """What one wheel's motor driver is told: PWM duty 0..255, direction, and the brake line."""

    pwm: int = 0
    forward: bool = True
    brake: bool = False

    def __post_init__(self) -> None:
        _check_int("pwm", self.pwm, 0, 255)

    @property
    def signed_pwm(self) -> int:
        """The PWM with its direction: positive forward, negative backward."""
        return self.pwm if self.forward else -self.pwm



@dataclass(frozen=True, slots=True)
class Outputs:
    """Everything one controller tick asks of the world.

    `tx` is the bytes to send on the wire now (usually empty; a 12-byte telemetry packet at 20 Hz);
    `servo_deg` the hatch servo's angle; `lcd` the display's two lines, each exactly 16 characters.
    """

    tx: bytes
    left: WheelDrive
    right: WheelDrive
    servo_deg: int
    lcd: tuple[str, str]


class Motors(Protocol):
    """The two drive motors (A = left, B = right): direction, PWM and brake pins per wheel."""

    def set(self, left: WheelDrive, right: WheelDrive) -> None:
        """Drive both wheels as told until the next call."""


class Ultrasonics(Protocol):
    """The four ultrasonic rangers; the driver refreshes them at its own rate (20 Hz on the robot)."""

    def read(self) -> tuple[int, int, int, int]:
        """The latest left, right, front, back distances in whole cm, 0..255, 200 when no echo."""


class Imu(Protocol):
    """The MPU6050 (I2C 0x68); only its gyro Z axis is used."""

    def gyro_z_raw(self) -> int:
        """The raw int16 gyro Z: 131 LSB per °/s, positive clockwise seen from above."""


class PayloadButton(Protocol):
    """The push-button under the tray (pin A0)."""

    def pressed(self) -> bool:
        """True while the tray is present."""


class HatchServo(Protocol):
    """The MG90S locking the hatch (pin 10, pulses 500-2500 µs for 0-180°)."""

    def write(self, deg: int) -> None:
        """Move the servo to `deg` degrees (0..180)."""


class Lcd(Protocol):
    """The 16×2 I2C display (address 0x27)."""

    def show(self, line1: str, line2: str) -> None:
        """Display the two lines (each 16 characters)."""


class BatteryGauge(Protocol):
    """Whatever knows the battery's charge."""

    def percent(self) -> int | None:
        """Charge in percent 0..100, or None when unknown."""


class Controller(Protocol):
    """A tick-driven base controller (see `rdbot.base.controller.BaseController`)."""

    def tick(self, now: float, received: bytes, readings: Readings) -> Outputs:
        """Advance to time `now` (seconds, monotonic) with the bytes received and the sensor sample."""


@dataclass(frozen=True, slots=True)
class Hardware:
    """The base's peripherals, real pins or simulated, bundled for `run_once`."""

    motors: Motors
    ultrasonics: Ultrasonics
    imu: Imu
    button: PayloadButton
    servo: HatchServo
    lcd: Lcd
    battery: BatteryGauge


def read_sensors(hardware: Hardware) -> Readings:
    """Sample every sensor once."""
    left, right, front, back = hardware.ultrasonics.read()
    return Readings(
        left, right, front, back, hardware.imu.gyro_z_raw(), hardware.button.pressed(),
        hardware.battery.percent(),
    )


def apply_outputs(hardware: Hardware, outputs: Outputs) -> None:
    """Drive every actuator as `outputs` says."""
    hardware.motors.set(outputs.left, outputs.right)
    hardware.servo.write(outputs.servo_deg)
    hardware.lcd.show(*outputs.lcd)


def run_once(controller: Controller, hardware: Hardware, link: Link, now: float) -> Outputs:
    """One loop of the base: read the link and the sensors, tick, send telemetry, drive the actuators."""
    outputs = controller.tick(now, link.read(), read_sensors(hardware))
    if outputs.tx:
        link.write(outputs.tx)
    apply_outputs(hardware, outputs)
    return outputs
