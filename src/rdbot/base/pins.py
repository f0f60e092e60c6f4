"""The pinout of both controllers (seed-overview.txt, "Hardware Specification & Pinout") in one table."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from rdbot.settings import from_settings

_ESP32 = ("sd_cs", "sd_mosi", "sd_sck", "sd_miso", "uart_tx", "uart_rx", "keypad_rows", "keypad_cols")


@dataclass(frozen=True, slots=True)
class Pinout:
    """Where every peripheral is wired; override any field from a site's [base.pins] table.

    Base (Arduino): motor A is the left wheel, motor B the right; each ultrasonic ranger uses one pin
    for trigger and echo. Brain (ESP32): the SD card on SPI, Serial2 to the base, the 4×4 keypad.
    """

    motor_left_dir: int = 12
    motor_right_dir: int = 13
    motor_left_pwm: int = 3
    motor_right_pwm: int = 11
    motor_left_brake: int = 9
    motor_right_brake: int = 8
    ultrasonic_left: int = 4
    ultrasonic_right: int = 5
    ultrasonic_front: int = 6
    ultrasonic_back: int = 7
    servo: int = 10
    payload_button: str = "A0"
    battery_sense: str = "A1"  # the battery's voltage through a divider (docs/hardware.md)
    lcd_i2c_address: int = 0x27
    imu_i2c_address: int = 0x68
    sd_cs: int = 4
    sd_mosi: int = 23
    sd_sck: int = 18
    sd_miso: int = 19
    uart_tx: int = 17
    uart_rx: int = 16
    keypad_rows: tuple[int, ...] = (32, 33, 15, 26)
    keypad_cols: tuple[int, ...] = (27, 14, 12, 13)

    def __post_init__(self) -> None:
        if len(self.keypad_rows) != 4 or len(self.keypad_cols) != 4:
            raise ValueError("keypad_rows and keypad_cols must list 4 pins each (a 4×4 keypad)")
        base = [(f.name, getattr(self, f.name)) for f in fields(self)
                if f.name not in _ESP32 and not f.name.endswith("_address")]
        brain = [(name, pin) for name in _ESP32 for pin in _as_tuple(getattr(self, name))]
        for controller, pins in (("Arduino", base), ("ESP32", brain)):
            _check_unique(controller, pins)

    @classmethod
    def from_settings(cls, settings: Mapping[str, Any]) -> Pinout:
        """The default pinout with the site's [base.pins] overrides applied."""
        return from_settings(cls, settings, "base.pins")


def _as_tuple(value: int | tuple[int, ...]) -> tuple[int, ...]:
    return value if isinstance(value, tuple) else (value,)


def _check_unique(controller: str, pins: list[tuple[str, int | str]]) -> None:
    seen: dict[int | str, str] = {}
    for name, pin in pins:
        if pin in seen:
            raise ValueError(
                f"{controller} pin {pin} is wired to both {seen[pin]} and {name}: give each its own pin"
            )
        seen[pin] = name
