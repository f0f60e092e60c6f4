"""Firmware benchmark: the Uno image's flash and RAM, and the core's worst-case tick in AVR cycles.

Run: python bench/firmware.py. Builds firmware/base (make) and its bench image
(firmware/base/bench/bench_main.cpp: the core's tick between two reads of Timer1 counting CPU cycles,
12 ms ticks of core time through calibration, cruising with the centering law at work, a full
64-byte UART buffer of commands every tick, pivots, and repeated obstacle stops), runs that in
Debian's `simavr` (an ATmega328P at 16 MHz, cycle-exact), and prints each regime's worst and mean
tick next to the 2 ms target and the 12 ms ramp tick.
"""

from __future__ import annotations

import argparse
import re
import subprocess

import baseline
from rdbot.base.firmware import FIRMWARE_DIR

CPU_HZ = 16_000_000
TARGET_CYCLES = CPU_HZ * 2 // 1000  # the target: 2 ms
TICK_CYCLES = CPU_HZ * 12 // 1000  # the ramp's 12 ms tick
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _make(*targets: str) -> str:
    result = subprocess.run(["make", "-C", str(FIRMWARE_DIR), *targets], capture_output=True, text=True)
    if result.returncode:
        raise SystemExit(f"make {' '.join(targets)} failed:\n{result.stdout}{result.stderr}")
    return result.stdout


def image_size() -> tuple[int, int]:
    """Flash and static RAM of build/base.elf, bytes, as the build's budget check prints them."""
    match = re.search(r"flash (\d+) of .* static RAM (\d+) of", _make())
    if not match:
        raise SystemExit("the firmware build printed no size line")
    return int(match[1]), int(match[2])


def avr_ticks() -> dict[str, tuple[int, int, int]]:
    """regime -> (ticks, worst cycles, mean cycles), from the bench image run in simavr."""
    _make("bench")
    elf = FIRMWARE_DIR / "build" / "bench.elf"
    run = subprocess.run(["simavr", "-m", "atmega328p", "-f", str(CPU_HZ), str(elf)], capture_output=True,
                         text=True, timeout=300)
    text = _ANSI.sub("", run.stdout + run.stderr)
    rows = re.findall(r"(\w+) ticks (\d+) worst (\d+) mean (\d+)", text)
    if not rows or "done" not in text:
        raise SystemExit(f"simavr gave no figures:\n{text}")
    return {name: (int(t), int(w), int(m)) for name, t, w, m in rows}


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    flash, ram = image_size()
    print(f"base.elf: flash {flash} B ({flash / 32768:.0%} of the Uno's 32 KB; budget 24576), "
          f"static RAM {ram} B ({ram / 2048:.0%} of 2 KB; budget 1200)")
    print(f"{'regime':<12} {'ticks':>6} {'worst cycles':>13} {'worst ms':>9} {'mean cycles':>12} "
          f"{'worst/2 ms':>11} {'worst/12 ms':>12}")
    for name, (ticks, worst, mean) in avr_ticks().items():
        print(f"{name:<12} {ticks:>6} {worst:>13} {worst / CPU_HZ * 1000:>9.3f} {mean:>12} "
              f"{worst / TARGET_CYCLES:>11.2f} {worst / TICK_CYCLES:>12.3f}")


if __name__ == "__main__":
    baseline.main_or_compare(main)
