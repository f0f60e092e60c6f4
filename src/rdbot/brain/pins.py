"""The brain's computer's pins: a Raspberry Pi's, as BCM GPIO numbers, from a site's [brain.pins] table.

The seed's brain was an ESP32 (its pins stay in `rdbot.base.pins.Pinout`: keypad rows 32, 33, 15,
26 and columns 27, 14, 12, 13, Serial2 on 17/16); R.D's brain runs Linux, on a Raspberry Pi.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from rdbot.settings import from_settings

_UART = (14, 15)  # the Pi's /dev/serial0 (TXD, RXD), the line to the base when not over USB
_I2C_SPI = (0, 1, 2, 3, 7, 8, 9, 10, 11)  # ID EEPROM, I2C1, SPI0: kept free for HATs


@dataclass(frozen=True, slots=True)
class BrainPins:
    """The 4×4 keypad's row and column pins (BCM numbers); rows are driven, columns pulled up."""

    keypad_rows: tuple[int, ...] = (5, 6, 13, 19)
    keypad_cols: tuple[int, ...] = (12, 16, 20, 21)

    def __post_init__(self) -> None:
        pins = (*self.keypad_rows, *self.keypad_cols)
        if len(self.keypad_rows) != 4 or len(self.keypad_cols) != 4:
            raise ValueError("brain.pins: keypad_rows and keypad_cols must list 4 BCM pins each (4×4 keypad)")
        for pin in pins:
            if not 0 <= pin <= 27:
                raise ValueError(f"brain.pins: BCM pin {pin} is not a Raspberry Pi GPIO (0-27)")
            if pin in _UART:
                raise ValueError(f"brain.pins: BCM {pin} is the Pi's UART to the base: pick another")
            if pin in _I2C_SPI:
                raise ValueError(f"brain.pins: BCM {pin} belongs to I2C, SPI or the HAT EEPROM: pick another")
        if len(set(pins)) != len(pins):
            raise ValueError("brain.pins: a BCM pin is wired twice in keypad_rows and keypad_cols")

    @classmethod
    def from_settings(cls, brain_settings: Mapping[str, Any]) -> BrainPins:
        """The default pins with the site's [brain.pins] overrides applied."""
        return from_settings(cls, brain_settings.get("pins", {}), "brain.pins")
