"""`rdbot scenario run`: one seeded scenario in virtual time, as fast as the machine goes, measured
(rdbot.run.scenario); the command's other verbs, `suite` and `soak`, are rdbot.cli.suite's and
rdbot.cli.soak's."""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path
from typing import Any

from rdbot.cli import soak, suite
from rdbot.cli.errors import CliError
from rdbot.cli.options import (
    add_camera_mode,
    add_site,
    check_counts,
    check_seconds,
    check_writable,
    data_folder,
    rooms,
    site_arg,
)
from rdbot.cli.recording import add_options as record_options
from rdbot.cli.recording import check as check_record
from rdbot.cli.recording import recording_path
from rdbot.cli.recording import report as write_report
from rdbot.cli.recording import start as start_recording

DEFAULT_ORDERS = "F-032,F-024,F-041"


def register(subparsers: Any) -> None:
    """Add `rdbot scenario run`, `suite` and `soak`."""
    scenario = subparsers.add_parser(
        "scenario", help="run simulated scenarios headless and measure them",
        description="Run seeded simulations in virtual time, as fast as the machine goes, and measure them.",
    )
    verbs = scenario.add_subparsers(title="verbs", metavar="VERB", required=True)
    run = verbs.add_parser(
        "run",
        help="run one seeded scenario to completion and print its summary",
        description="Simulate the robot, the base and the brain in virtual time until every order is "
        "delivered or failed and the robot is home; print deliveries, safety, localisation and speed.",
    )
    add_site(run)
    run.add_argument("--seed", type=int, default=0, help="seed of every noise source (default 0)")
    run.add_argument("--orders", default=DEFAULT_ORDERS, metavar="ROOMS",
                     help="rooms, in order, any case (default %(default)s)")
    run.add_argument("--people", type=int, default=0,
                     help="pedestrians walking the corridors (default %(default)s)")
    run.add_argument("--trolleys", type=int, default=0,
                     help="trolleys parked in corridors, off the map (default %(default)s)")
    run.add_argument("--faults", default="",
                     help='link faults, e.g. "drop=0.01,flip=0.001,cut=60+5" (default: none)')
    run.add_argument("--battery", type=float, default=None, metavar="PERCENT",
                     help="battery charge at the start, 0-100 (default: the simulator's start charge)")
    run.add_argument("--max-sim-s", type=float, default=None, metavar="S",
                     help="give up after this many simulated seconds (default 120 + 900 per order)")
    run.add_argument("--data", type=Path, default=None, metavar="DIR",
                     help="keep the store in this folder (default: a temporary one)")
    run.add_argument("--json", type=Path, default=None, metavar="PATH",
                     help="also write the summary as JSON here")
    run.add_argument("--base", choices=("python", "firmware"), default="python",
                     help="the Python base controller or the firmware in simavr (default %(default)s)")
    run.add_argument("--firmware", type=Path, default=None, metavar="ELF",
                     help="the firmware for --base firmware (default firmware/base/build/base.elf)")
    run.add_argument("--step", choices=("event", "fixed"), default="fixed",
                     help="step from event to event, or every 5 ms (the reference; the firmware base always "
                     "steps fixed) (default %(default)s)")
    record_options(run, live=False, report=True)
    add_camera_mode(run)
    run.set_defaults(run=_run)
    suite.add_verb(verbs)
    soak.add_verb(verbs)


def _run(args: argparse.Namespace) -> int:
    from rdbot.base.simavr import FirmwareError
    from rdbot.protocol import parse_faults
    from rdbot.record.recorder import Recorder
    from rdbot.run import scenario
    from rdbot.run.lockstep import SimOptions, scenario_trolleys

    check_counts(args, "people", "trolleys", "seed")
    if args.battery is not None and not (math.isfinite(args.battery) and 0 <= args.battery <= 100):
        raise CliError(f"--battery must be a charge in percent from 0 to 100, got {args.battery}")
    if args.max_sim_s is not None:
        check_seconds("--max-sim-s", args.max_sim_s)
    data = data_folder(args.data) if args.data is not None else None
    if args.json is not None:
        check_writable(args.json, "--json")
    check_record(args)
    site = site_arg(args.site)
    orders = rooms(site, args.orders, "--orders")
    try:
        faults = parse_faults(args.faults)
    except ValueError as exc:
        raise CliError(f"--faults: {exc}") from None
    options = SimOptions(
        seed=args.seed, people=args.people, obstacles=scenario_trolleys(site, args.trolleys, args.seed),
        faults=faults, orders=orders, battery_pct=args.battery, firmware=_firmware(args),
        camera_frames=args.camera == "frames", stepping=args.step,
    )
    try:
        with tempfile.TemporaryDirectory(prefix="rdbot-scenario-") as tmp:
            sim = scenario.simulation(site, data or Path(tmp), options)
            record = recording_path(args, Path(tmp))
            recorder = start_recording(Recorder.for_simulation(sim), args, _quiet, record) if record else None
            try:
                bar = _bar if sys.stderr.isatty() else None
                result = scenario.run(sim, max_sim_s=args.max_sim_s, progress=bar)
            finally:
                if recorder is not None:
                    recorder.close()
                sim.close()
            if args.report is not None:
                write_report(args, site, record, result)
    except FirmwareError as exc:
        raise CliError(f"--firmware: {exc}") from None
    if sys.stderr.isatty():
        print("\r" + " " * 60 + "\r", end="", file=sys.stderr)
    print(scenario.format_summary(result))
    if args.json:
        try:
            args.json.write_text(json.dumps(result, indent=2) + "\n")
        except OSError as exc:
            raise CliError(f"cannot write --json {args.json}: {exc.strerror or exc}") from None
    return 0 if result["failed"] == 0 and result["unfinished"] == 0 and result["collisions"] == 0 else 1


def _firmware(args: argparse.Namespace) -> Path | None:
    """The ELF `--base firmware` runs (the built firmware/base by default); None for the Python base."""
    if args.base == "python":
        if args.firmware is not None:
            raise CliError("--firmware goes with --base firmware: add it, or drop --firmware")
        return None
    from rdbot.base.simavr import SIM_DIR

    return args.firmware if args.firmware is not None else SIM_DIR.parent / "base" / "build" / "base.elf"


def _quiet(_text: str) -> None:
    """Say nothing: a scenario prints only its summary."""


def _bar(done: float, total: float) -> None:
    width = 30
    filled = int(width * min(1.0, done / total)) if total else width
    line = f"\r[{'#' * filled}{'.' * (width - filled)}] {done:6.0f} s simulated"
    print(line, end="", file=sys.stderr, flush=True)
