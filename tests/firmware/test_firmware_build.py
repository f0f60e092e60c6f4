"""The Uno image builds within its budgets, and the firmware's pinout and figures are the Python base's."""

from __future__ import annotations

import dataclasses
import re
import subprocess

from rdbot.base import BaseConfig, Pinout
from rdbot.base.firmware import FIRMWARE_DIR, FirmwareCodec
from rdbot.base.fixed import Fixed


def test_the_uno_image_is_built_within_its_flash_and_ram_budgets(avr_build):
    match = re.search(r"flash (\d+) of 24576 B budget .* static RAM (\d+) of 1200 B budget", avr_build)
    assert match, avr_build
    flash, ram = int(match[1]), int(match[2])
    assert 4000 < flash <= 24 * 1024 and 100 < ram <= 1200
    for name in ("base.hex", "base.elf"):
        assert (FIRMWARE_DIR / "build" / name).stat().st_size > 0
    hex_lines = (FIRMWARE_DIR / "build" / "base.hex").read_text().splitlines()
    assert hex_lines[-1] == ":00000001FF" and all(line.startswith(":") for line in hex_lines)


def test_the_build_fails_past_a_budget(avr_build):
    for budget in ("FLASH_BUDGET=4000", "RAM_BUDGET=100"):
        result = subprocess.run(["make", "-C", str(FIRMWARE_DIR), "budget", budget], capture_output=True,
                                text=True)
        assert result.returncode != 0 and "over budget" in result.stdout, budget


def test_the_pinout_header_is_the_python_pinout():
    text = (FIRMWARE_DIR / "pins.h").read_text()
    header = dict(re.findall(r"constexpr uint8_t (\w+) = (\w+);", text))
    pinout = Pinout()
    base = {f.name for f in dataclasses.fields(Pinout)} - {"sd_cs", "sd_mosi", "sd_sck", "sd_miso", "uart_tx",
                                                             "uart_rx", "keypad_rows", "keypad_cols"}
    assert set(header) == {name.upper() for name in base}
    for name in base:
        value = getattr(pinout, name)
        assert header[name.upper()] == (value if isinstance(value, str) else
                                        hex(value) if name.endswith("_address") else str(value)), name


def test_the_compiled_figures_are_the_python_base_defaults(library):
    codec = FirmwareCodec(library)
    config, fixed = BaseConfig(), Fixed.of(BaseConfig())
    compared = 0
    for source in (config, fixed):
        for field in dataclasses.fields(source):
            value = getattr(source, field.name)
            compiled = codec.config(field.name)
            if compiled is not None:
                assert compiled == value, field.name
                compared += 1
    assert codec.config("event_queue") == 8
    assert compared >= 30
    assert codec.config("unknown") is None


def test_the_wiring_table_of_the_docs_is_generated_from_the_header():
    from pathlib import Path

    from rdbot.base.wiring import PINS_H, wiring_table

    docs = (Path(__file__).resolve().parents[2] / "docs" / "hardware.md").read_text("utf-8")
    between = docs.split("<!-- wiring:begin -->\n")[1].split("<!-- wiring:end -->")[0]
    assert between == wiring_table(PINS_H.read_text("utf-8"))
    assert "| `battery_sense` | A1 | PC1 (ADC1) |" in between and between.count("\n") == 17
