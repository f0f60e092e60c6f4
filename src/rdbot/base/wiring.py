"""The base's wiring table, generated from the firmware's pinout header (firmware/base/pins.h).

`python -m rdbot.base.wiring [pins.h]` prints the Markdown table that docs/hardware.md carries
between its `wiring` markers; a test keeps the two equal, so the page never drifts from the header.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

PINS_H = Path(__file__).resolve().parents[3] / "firmware" / "base" / "pins.h"
_LINE = re.compile(r"^constexpr uint8_t (\w+) = (\w+);\s*//\s*(.+)$")


def _avr_pin(value: str) -> str:
    """The Uno pin's AVR port bit (D0-D7 PD, D8-D13 PB, A0-A5 PC)."""
    if value.startswith("A"):
        return f"PC{value[1:]} (ADC{value[1:]})"
    number = int(value)
    return f"PD{number}" if number < 8 else f"PB{number - 8}"


def wiring_table(header: str) -> str:
    """The Markdown table of every `constexpr` pin and address in the header's text."""
    rows = ["| name (`rdbot.base.pins`) | Uno pin | AVR | wired to |", "|---|---|---|---|"]
    for line in header.splitlines():
        match = _LINE.match(line.strip())
        if not match:
            continue
        name, value, what = match.groups()
        if name.endswith("_ADDRESS"):
            pin, avr = f"I2C {value}", "TWI (A4 SDA, A5 SCL)"
        else:
            pin, avr = (value if value.startswith("A") else f"D{value}"), _avr_pin(value)
        rows.append(f"| `{name.lower()}` | {pin} | {avr} | {what} |")
    if len(rows) == 2:
        raise ValueError("no `constexpr uint8_t NAME = VALUE;  // what` lines in the pinout header")
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the table for the header named on the command line (default: the checkout's)."""
    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else PINS_H
    sys.stdout.write(wiring_table(path.read_text("utf-8")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
