"""Full-stack benchmark: the lock-step real-time factor, and the real-time brain's latency and CPU.

Run: `python bench/scenario.py [--seed 1] [--samples 200] [--skip-realtime] [--skip-scale]
[--step event|fixed] [--baseline REV]`.

(a) Lock-step, one core, simulated seconds per CPU second of this process (process_time, so
    other load on a shared machine does not count), on the standard scenario: floor-f, one
    robot, six pedestrians, three deliveries (F-032, F-024, F-041), seed fixed. Peers in the
    same run: world + base + link + shell with the brain replaced by a replay of the commands it
    sent (what the brain costs is the difference), and the brain alone (BrainService with its
    store) fed the telemetry, detections and requests it received. Then a cProfile of the full
    run: own time by area and the top functions.
(b) Real time: `rdbot brain --no-supervisor` as its own process on a pseudo-terminal; this
    process plays the base, sending telemetry at 20 Hz. "The command it causes" is a command the
    brain sends in the same tick as the packet that causes it, with no wait for a navigation step:
    a battery reading below 20 % at rest puts the mission in NEEDS_CHARGE and sends LCD_MSG 7
    ("Batterie faible"), one at or above 80 % ends it with LCD_MSG 4; each is persisted to the
    store before it is sent, as every state change is. Latency = from the moment the packet's last
    byte is written into the pty until the command's last byte is read back (p50, p99; target
    p99 <= 5 ms). Peers: the same tick timed in-process (what the brain itself costs), and a
    Python process that only echoes bytes on a pty (what the pty and two processes cost).
    The obstacle event (1) causes a STOP in the same tick (the base has already stopped; the
    brain makes it stay so), with no store write before it: measured too, while the brain drives.
(c) The brain's CPU use (utime + stime of its process, /proc/PID/stat) idle (MISSION_IDLE,
    telemetry at 20 Hz, no dashboard) and while driving (a delivery with `rdbot base` on a
    null-modem, the robot on its way to the room).
(d) The scale table (bench/scale.py): the full stack's cost against people (0, 6, 25, 100), the
    floor's size (floor-f and a generated floor 4x its area) and the deliveries per run.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import baseline
import scale
from rdbot.brain.core import BrainCore
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.run.service import BrainService
from rdbot.sites import demo_site
from rdbot.store import Store
from scenario_realtime import Sink, realtime

ORDERS = ("F-032", "F-024", "F-041")
PEOPLE = 6

# ---- (a) lock-step ------------------------------------------------------------------------------


def _options(seed: int, stepping: str) -> SimOptions:
    return SimOptions(seed=seed, people=PEOPLE, orders=ORDERS, stepping=stepping)


def full_stack(options: SimOptions, folder: Path) -> tuple[dict[str, Any], float, list[tuple]]:
    """Run the standard scenario; its summary, CPU seconds, and every brain tick's inputs and commands."""
    sim = scenario.simulation(demo_site(), folder / "full", options)
    ticks: list[tuple] = []
    real_tick = sim.service.tick

    def recording_tick(telemetry=b"", detections=(), requests=()):
        out = real_tick(telemetry, detections, requests)
        ticks.append((sim.now, bytes(telemetry), tuple(detections), tuple(requests), out.command))
        return out

    sim.service.tick = recording_tick  # type: ignore[method-assign]  # a bench's tap, not production
    began = time.process_time()
    result = scenario.run(sim)
    cpu = time.process_time() - began
    sim.close()
    return result, cpu, ticks


def without_brain(options: SimOptions, folder: Path, ticks: list[tuple], sim_s: float) -> float:
    """CPU seconds of world + base + link + shell for `sim_s`, the brain replaced by its recorded commands."""
    sim = Simulation(demo_site(), folder / "replay.sqlite", options)
    commands = iter([(t[0], t[4]) for t in ticks if t[4]])
    pending = next(commands, None)

    def replay(telemetry=b"", detections=(), requests=()):
        nonlocal pending
        while pending is not None and pending[0] <= sim.now:
            sim.brain_link.write(pending[1])
            pending = next(commands, None)

    sim.service.tick = replay  # type: ignore[method-assign]
    began = time.process_time()
    sim.run_for(sim_s)
    cpu = time.process_time() - began
    sim.close()
    return cpu


def brain_alone(folder: Path, ticks: list[tuple]) -> float:
    """CPU seconds of a fresh BrainService (core + store) fed the recorded ticks at their times."""
    site = demo_site()
    store = Store(folder / "brain.sqlite")
    clock = [0.0]
    service = BrainService(site, BrainCore(site), store, Sink(), lambda: clock[0], simulation=True)
    began = time.process_time()
    for now, telemetry, detections, requests, _command in ticks:
        clock[0] = now
        service.tick(telemetry, detections, requests)
    cpu = time.process_time() - began
    store.close()
    return cpu


def _area(filename: str) -> str:
    marker = f"{os.sep}rdbot{os.sep}"
    if marker in filename:
        parts = filename.split(marker, 1)[1].split(os.sep)
        return "rdbot." + parts[0].removesuffix(".py") if len(parts) > 1 else "rdbot"
    if "sqlite" in filename:
        return "sqlite3"
    if "numpy" in filename:
        return "numpy"
    return "builtins and other" if filename.startswith("~") or "<" in filename else "python stdlib/other"


def profile(options: SimOptions, folder: Path) -> str:
    """The full scenario under cProfile: own time by area, then the top functions."""
    sim = scenario.simulation(demo_site(), folder / "profiled", options)
    profiler = cProfile.Profile()
    profiler.enable()
    scenario.run(sim)
    profiler.disable()
    sim.close()
    stats = pstats.Stats(profiler)
    by_area: dict[str, float] = defaultdict(float)
    rows = []
    for (filename, line, name), (_cc, calls, own, cumulative, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        by_area[_area(filename)] += own
        rows.append((own, cumulative, calls, f"{_area(filename)}:{Path(filename).name}:{line}({name})"))
    total = sum(by_area.values())
    lines = ["  own time by area:"]
    lines += [f"    {area:<28} {100 * own / total:5.1f} %"
              for area, own in sorted(by_area.items(), key=lambda item: -item[1]) if own / total >= 0.005]
    lines.append("  top 15 functions by own time (own s, cumulative s, calls):")
    lines += [f"    {own:7.2f} {cum:7.2f} {calls:9d}  {where}"
              for own, cum, calls, where in sorted(rows, reverse=True)[:15]]
    return "\n".join(lines)


def lockstep(seed: int, stepping: str) -> None:
    options = _options(seed, stepping)
    with tempfile.TemporaryDirectory(prefix="rdbot-bench-") as tmp:
        folder = Path(tmp)
        result, full_cpu, ticks = full_stack(options, folder)
        sim_s = float(result["sim_s"])
        replay_cpu = without_brain(options, folder, ticks, sim_s)
        brain_cpu = brain_alone(folder, ticks)
        print(f"(a) lock-step, floor-f, seed {seed}, {PEOPLE} people, orders {', '.join(ORDERS)}: "
              f"{result['delivered']} delivered, {result['failed']} failed, "
              f"{result['collisions']} collisions, {sim_s:.0f} s simulated, {len(ticks)} brain ticks")
        print("    simulated seconds per CPU second (one core)           rtf     CPU s")
        for name, cpu in (("full stack (world+base+link+brain+store)", full_cpu),
                          ("peer: world+base+link+shell, brain replayed", replay_cpu),
                          ("peer: brain alone (core+store), recorded input", brain_cpu)):
            print(f"    {name:<52} {sim_s / cpu:7.0f}x {cpu:7.2f}")
        print("    target: full stack >= 200x on one core")
        print("    cProfile of the full stack:")
        print(profile(options, folder))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=1, help="the lock-step scenario's seed (default 1)")
    parser.add_argument("--samples", type=int, default=200, help="latency samples (default 200)")
    parser.add_argument("--skip-lockstep", action="store_true", help="only the real-time part")
    parser.add_argument("--skip-realtime", action="store_true", help="only the lock-step part")
    parser.add_argument("--skip-scale", action="store_true", help="no scale table (d)")
    parser.add_argument("--step", choices=("event", "fixed"), default="fixed",
                        help="the lock-step runner's stepping (default %(default)s)")
    args = parser.parse_args()
    if not args.skip_lockstep:
        lockstep(args.seed, args.step)
        if not args.skip_scale:
            with tempfile.TemporaryDirectory(prefix="rdbot-bench-scale-") as tmp:
                print("\n".join(scale.table(args.seed, Path(tmp))))
    if not args.skip_realtime:
        realtime(args.samples)


if __name__ == "__main__":
    baseline.main_or_compare(main)
