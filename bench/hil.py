"""Hardware-in-the-loop benchmark: simavr's speed running a firmware, busy-polling and sleeping.

Run: python bench/hil.py [--seconds S] [--elf FIRMWARE.elf]. Builds firmware/sim and the test
sketch firmware/sim/test/boardtest, then runs the sketch for S simulated seconds (default 5) four
ways: its loop() busy-polling the UART, or sleeping (SLEEP_MODE_IDLE) between Timer0's ticks; each
in 100 ms runs of the harness, and in 5 ms ticks through SimavrBase (the lock-step runner's
step, sensors set and outputs read each time). Prints simulated seconds per wall second (the
real-time factor) and effective MHz (AVR cycles per wall second), both sides of each ratio in
the same run; a real Uno is 1x, 16 MHz. With --elf (e.g. firmware/base/build/base.elf), that
firmware as it runs by itself, and one lock-step delivery (floor-f, seed 3, room F-030) with it as
the base next to the same delivery with the Python base: simulated s, wall s, real-time factor.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import baseline
from rdbot.base.hal import Readings
from rdbot.base.simavr import F_CPU, SIM_DIR, Harness, SimavrBase
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import demo_site

SKETCH = SIM_DIR / "test" / "boardtest"
CHUNK_S = 0.1
TICK_S = 0.005
READINGS = Readings(80, 90, 150, 200, 120, False, 80)


def _build_sketch(out: Path) -> Path:
    subprocess.run(["make", "-s", "-C", str(SKETCH), f"OBJDIR={out}"], check=True, capture_output=True)
    return out / "boardtest_.elf"


def _child_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _harness_run(elf: Path, seconds: float, sleepy: bool) -> tuple[float, float]:
    """Wall seconds, and simavr's CPU seconds, for `seconds` of simulated time in CHUNK_S runs.

    The CPU time is the harness process's whole life (its 0.3 s start-up included): on a machine
    shared with other work it is the fairer figure, the wall time the one a user waits.
    """
    harness = Harness(elf)
    cpu = _child_cpu_s()
    try:
        harness.run(round(0.3 * F_CPU))
        if sleepy:
            harness.exchange(["uart 7a"])  # 'z': sleep between loop()s
            harness.run(round(0.01 * F_CPU))
        chunk = round(CHUNK_S * F_CPU)
        start = time.perf_counter()
        for _ in range(round(seconds / CHUNK_S)):
            harness.run(chunk)
        wall = time.perf_counter() - start
    finally:
        harness.close()
    return wall, _child_cpu_s() - cpu


def _ticked(elf: Path, seconds: float, sleepy: bool) -> float:
    """Wall seconds for `seconds` of SimavrBase.tick every TICK_S (after a 0.3 s start-up)."""
    base = SimavrBase(elf)
    try:
        now = 0.0
        while now < 0.3:
            base.tick(now, b"", READINGS)
            now += TICK_S
        base.tick(now, b"z" if sleepy else b"", READINGS)
        start = time.perf_counter()
        for _ in range(round(seconds / TICK_S)):
            now += TICK_S
            base.tick(now, b"", READINGS)
        return time.perf_counter() - start
    finally:
        base.close()


def _row(name: str, sim_s: float, wall_s: float, cpu_s: float | None = None) -> None:
    cpu = "" if cpu_s is None else f"; per CPU s of simavr {(sim_s + 0.3) / cpu_s:6.2f}x"
    print(f"  {name:48} {sim_s:4.1f} s in {wall_s:6.2f} s wall: {sim_s / wall_s:6.2f}x real time, "
          f"{sim_s * F_CPU / wall_s / 1e6:6.1f} MHz{cpu}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per run (default 5)")
    parser.add_argument("--elf", type=Path, default=None, help="also measure this firmware")
    args = parser.parse_args()
    subprocess.run(["make", "-s", "-C", str(SIM_DIR)], check=True)
    with tempfile.TemporaryDirectory(prefix="rdbot-hil-") as tmp:
        elf = _build_sketch(Path(tmp))
        s = args.seconds
        print(f"simavr (ATmega328P at 16 MHz) running firmware/sim/test/boardtest, {s:g} simulated s a row")
        (busy, busy_cpu), (sleepy, sleepy_cpu) = _harness_run(elf, s, False), _harness_run(elf, s, True)
        _row("busy loop(), 100 ms runs", s, busy, busy_cpu)
        _row("sleeping loop() (SLEEP_MODE_IDLE), 100 ms runs", s, sleepy, sleepy_cpu)
        print(f"  sleeping / busy: {busy / sleepy:.1f}x faster")
        busy_t, sleepy_t = _ticked(elf, s, False), _ticked(elf, s, True)
        _row("busy loop(), SimavrBase.tick every 5 ms", s, busy_t)
        _row("sleeping loop(), SimavrBase.tick every 5 ms", s, sleepy_t)
        print(f"  5 ms ticks / 100 ms runs, wall time: busy {busy_t / busy:.2f}x, "
              f"sleeping {sleepy_t / sleepy:.2f}x")
        if args.elf is not None:
            _row(f"{args.elf.name}, by itself, 100 ms runs", s, *_harness_run(args.elf, s, False))
            print("one lock-step delivery (floor-f, seed 3, F-030):")
            for name, firmware in (("Python base", None), (f"{args.elf.name} in simavr", args.elf)):
                result, cpu_s = _delivery(Path(tmp) / name.split()[0], firmware)
                print(f"  {name:48} {result['delivered']} delivered, {result['collisions']} collisions: "
                      f"{result['sim_s']:.0f} s in {result['wall_s']:.1f} s wall, {result['rtf']}x real time;"
                      f" per CPU s {result['sim_s'] / cpu_s:.1f}x")


def _delivery(data: Path, firmware: Path | None) -> tuple[dict[str, Any], float]:
    """The scenario's summary, and the CPU seconds it took (this process and simavr's)."""
    mine = resource.getrusage(resource.RUSAGE_SELF)
    cpu = mine.ru_utime + mine.ru_stime + _child_cpu_s()
    sim = scenario.simulation(demo_site(), data, SimOptions(seed=3, orders=("F-030",), firmware=firmware))
    try:
        result = scenario.run(sim)
    finally:
        sim.close()
    mine = resource.getrusage(resource.RUSAGE_SELF)
    return result, mine.ru_utime + mine.ru_stime + _child_cpu_s() - cpu


if __name__ == "__main__":
    baseline.main_or_compare(main)
