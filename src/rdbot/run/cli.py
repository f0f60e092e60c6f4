"""`rdbot scenario run`, `rdbot brain`, `rdbot base`, `rdbot null-modem`: the parts run together."""

from __future__ import annotations

import argparse
import errno
import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from rdbot.cli import CliError
from rdbot.record.hooks import add_options as record_options
from rdbot.record.hooks import check as check_record
from rdbot.record.hooks import recording_path
from rdbot.record.hooks import report as write_report
from rdbot.record.hooks import start as start_recording
from rdbot.run.suite_cli import add_options as suite_options
from rdbot.run.suite_cli import command as suite_command
from rdbot.vision.cli import add_camera_file_option, load_camera_file
from rdbot.web.accounts import AccountError, default_data_dir, open_accounts
from rdbot.web.certs import add_tls_option, check_tls
from rdbot.web.serving import add_exposure_args, exposure_from_args

DEFAULT_ORDERS = "F-032,F-024,F-041"


def register(subparsers: Any) -> None:
    """Add `rdbot sim`, `rdbot scenario`, `rdbot brain`, `rdbot base` and `rdbot null-modem`."""
    _register_sim(subparsers)
    _register_scenario(subparsers)
    _register_realtime(subparsers)
    _register_null_modem(subparsers)


def _add_site(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--site", default="floor-f",
                        help="a site file or a shipped site name (default %(default)s)")


def _register_sim(subparsers: Any) -> None:
    sim = subparsers.add_parser(
        "sim",
        help="the simulated hospital, robot and dashboard: open the printed URL and order a delivery",
        description="Start the simulated hospital floor, the robot (brain and base over the real wire) "
        "and the dashboard; print its URL and the demonstration credentials.",
    )
    _add_site(sim)
    sim.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    sim.add_argument("--port", type=int, default=8080, help="port to serve on (default 8080; 0 = any free)")
    add_exposure_args(sim)
    sim.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    sim.add_argument("--data", type=Path, default=None, metavar="DIR",
                     help=f"accounts and store folder (default {default_data_dir()}, the same as"
                     " `rdbot users` and `rdbot brain`; the simulation's store is sim.sqlite there)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the simulated world (default %(default)s)")
    sim.add_argument("--people", type=int, default=4,
                     help="pedestrians in the corridors (default %(default)s, whatever the site)")
    sim.add_argument("--demo", metavar="ROOMS", default=None,
                     help="let a scripted nurse and patients deliver to these rooms, e.g. F-032,F-024")
    record_options(sim)
    add_tls_option(sim)
    add_camera_file_option(sim)
    _add_camera_mode(sim)
    sim.set_defaults(run=_sim)


def _add_camera_mode(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--camera", choices=("geometric", "frames"), default="geometric",
                        help="the simulated phone camera: the geometric shortcut (default), or rendered "
                        "frames read by the real detector (OpenCV; slower)")


def _sim(args: argparse.Namespace) -> int:
    import asyncio

    from rdbot.run.simserve import serve_sim

    _check_speed(args.speed)
    _check_counts(args, "people", "seed")
    exposure = exposure_from_args(args)
    site = site_arg(args.site)
    demo = _rooms(site, args.demo, "--demo") if args.demo else ()
    data = data_folder(args.data)
    _check_bindable(args.host, args.port, any_port=True)
    _check_accounts(data, site.rooms)
    check_record(args)
    tls, camera = check_tls(args.tls), load_camera_file(args.camera_file)
    recorders: list[Any] = []
    recording = args.record is not None or args.foxglove is not None

    def record(sim: Any) -> None:
        from rdbot.record.recorder import Recorder

        recorders.append(start_recording(Recorder.for_simulation(sim), args, say))

    try:
        asyncio.run(serve_sim(site, data, host=args.host, port=args.port, speed=args.speed, seed=args.seed,
                              people=args.people, demo_orders=demo, exposure=exposure, on_ready=say,
                              started=record if recording else None, tls=tls, camera=camera,
                              camera_frames=args.camera == "frames"))
    except OSError as exc:
        raise CliError(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}") from None
    finally:
        for recorder in recorders:
            recorder.close()
    return 0


def _rooms(site: Any, text: str, option: str) -> tuple[str, ...]:
    from rdbot.sites.spelling import room_spelling  # rdbot.sites loads numpy: not for `--help`

    rooms = tuple(room_spelling(site.rooms, r) for r in text.split(",") if r.strip())
    unknown = [r.strip() for r in rooms if r not in site.rooms]
    if unknown or not rooms:
        known = ", ".join(site.rooms)
        raise CliError(f"{option}: unknown room(s) {', '.join(unknown) or '(none given)'}; "
                       f"{site.name} has {known}")
    return rooms


def _register_scenario(subparsers: Any) -> None:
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
    _add_site(run)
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
    _add_camera_mode(run)
    run.set_defaults(run=_run)
    suite = verbs.add_parser("suite", help="run a named set of scenarios, several at once, one merged report",
                             description="Run every scenario of a suite (a shipped one or a TOML file) in "
                             "--jobs processes; print the merged result in order; exit 1 if any run fails.")
    suite_options(suite)
    suite.set_defaults(run=suite_command)
    soak = verbs.add_parser(
        "soak", help="the real-time stack under seeded faults for M minutes; check its invariants",
        description="Run rdbot brain, rdbot base and a null-modem in real time with a ward ordering and "
        "typing codes, inject faults on a seeded schedule, and exit 0 only if every invariant held "
        "(docs/soak.md).",
    )
    _add_site(soak)
    soak.add_argument("--minutes", type=float, default=3.0, help="minutes of faults (default %(default)s)")
    soak.add_argument("--kill-every", type=float, default=60.0, metavar="S",
                      help="mean seconds between two kill -9 of the brain worker (default %(default)s)")
    soak.add_argument("--seed", type=int, default=0, help="seed of the fault schedule (default 0)")
    soak.add_argument("--speed", type=float, default=2.0, help="the base's simulated speed (default 2)")
    soak.add_argument("--data", type=Path, default=None, metavar="DIR",
                      help="keep the store and the logs in this new folder (default: a temporary one)")
    soak.add_argument("--json", type=Path, default=None, metavar="PATH",
                      help="also write the summary as JSON here")
    soak.set_defaults(run=_soak)


def _soak(args: argparse.Namespace) -> int:
    from rdbot.run.soak import soak_command

    return soak_command(args)


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from rdbot.base.simavr import FirmwareError
    from rdbot.protocol import parse_faults
    from rdbot.record.recorder import Recorder
    from rdbot.run import scenario
    from rdbot.run.lockstep import SimOptions, parked_trolleys

    _check_counts(args, "people", "trolleys", "seed")
    if args.battery is not None and not (math.isfinite(args.battery) and 0 <= args.battery <= 100):
        raise CliError(f"--battery must be a charge in percent from 0 to 100, got {args.battery}")
    if args.max_sim_s is not None:
        _check_seconds("--max-sim-s", args.max_sim_s)
    data = data_folder(args.data) if args.data is not None else None
    if args.json is not None:
        _check_writable(args.json, "--json")
    check_record(args)
    site = site_arg(args.site)
    rooms = _rooms(site, args.orders, "--orders")
    try:
        faults = parse_faults(args.faults)
    except ValueError as exc:
        raise CliError(f"--faults: {exc}") from None
    rng = np.random.default_rng(np.random.SeedSequence(args.seed).spawn(3)[2])
    home = site.markers[site.kitchen_marker].pose
    options = SimOptions(
        seed=args.seed, people=args.people, obstacles=parked_trolleys(site, args.trolleys, rng, (home,)),
        faults=faults, orders=rooms, battery_pct=args.battery, firmware=_firmware(args),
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


def say(text: str) -> None:
    """Print a line at once (the user is watching a long-running command)."""
    print(text, flush=True)


def _quiet(_text: str) -> None:
    """Say nothing: a scenario prints only its summary."""


def _bar(done: float, total: float) -> None:
    width = 30
    filled = int(width * min(1.0, done / total)) if total else width
    line = f"\r[{'#' * filled}{'.' * (width - filled)}] {done:6.0f} s simulated"
    print(line, end="", file=sys.stderr, flush=True)


def _register_realtime(subparsers: Any) -> None:
    brain = subparsers.add_parser(
        "brain",
        help="run the brain (missions, planning, dashboard) on a serial port, in real time",
        description="The ESP32's role: talks to the base over SERIAL, hosts the dashboard and the API. "
        "A supervisor restarts it if its loop hangs for --watchdog-s (the brain's 30 s watchdog); "
        "under systemd it notifies READY and WATCHDOG.",
    )
    _add_site(brain)
    brain.add_argument("--serial", required=True, help="the base's serial port, e.g. /dev/ttyUSB0")
    brain.add_argument("--host", default="127.0.0.1", help="address of the dashboard (default 127.0.0.1)")
    brain.add_argument("--port", type=int, default=8080, help="port of the dashboard (default 8080)")
    add_exposure_args(brain)
    brain.add_argument("--data", type=Path, default=None, metavar="DIR",
                       help=f"store and accounts folder (default {default_data_dir()})")
    brain.add_argument("--watchdog-s", type=float, default=30.0, metavar="S",
                       help="panic reset after a hang this long (default %(default)s s)")
    brain.add_argument("--no-supervisor", action="store_true", help="run the brain loop in this process")
    brain.add_argument("--virtual-base", action="store_true",
                       help="the base on SERIAL is `rdbot base` (simulated): offer the dashboard's keypad")
    brain.add_argument("--keypad", choices=("none", "gpio"), default="none",
                       help="gpio: read the robot's 4×4 keypad on a Raspberry Pi's GPIO, pins from "
                       "the site's [brain.pins] (default %(default)s)")
    record_options(brain, folder=True)
    add_tls_option(brain)
    add_camera_file_option(brain)
    brain.set_defaults(run=_brain)
    base = subparsers.add_parser(
        "base",
        help="run a virtual base (base controller + simulated robot) on a serial port, in real time",
        description="The Arduino's role played by the simulator, on the other end of the brain's serial "
        "line; its phone camera posts detections to the brain's /aruco.",
    )
    _add_site(base)
    base.add_argument("--serial", required=True, help="serial port (one end of a pty pair or socat link)")
    base.add_argument("--brain-url", default="http://127.0.0.1:8080",
                      help="where the brain's API is (default %(default)s)")
    base.add_argument("--camera-token", default=None, help="the camera token (`rdbot users camera-token`)")
    base.add_argument("--seed", type=int, default=0, help="seed of the simulated world (default %(default)s)")
    base.add_argument("--people", type=int, default=0,
                      help="pedestrians in the corridors (default %(default)s)")
    base.add_argument("--speed", type=float, default=1.0,
                      help="run this many times faster than real time (default %(default)s)")
    base.add_argument("--duration", type=float, default=None, metavar="S",
                      help="stop after this many simulated seconds (default: run until stopped)")
    base.add_argument("--firmware", type=Path, default=None, metavar="ELF",
                      help="run this AVR firmware (e.g. firmware/base/build/base.elf) in simavr as the base, "
                      "in place of the Python base controller")
    base.set_defaults(run=_base)


def site_arg(name: str) -> Any:
    """The site named by a --site argument (a file or a shipped name); a one-line CliError if not."""
    from rdbot.sites import SiteError, resolve_site

    try:
        return resolve_site(name)
    except (SiteError, OSError, ValueError) as exc:
        raise CliError(str(exc)) from None


def _open_serial(port: str) -> Any:
    from rdbot.protocol import LinkError, SerialLink

    try:
        return SerialLink.open(port)
    except LinkError as exc:
        raise CliError(str(exc)) from None


def _brain(args: argparse.Namespace) -> int:
    from rdbot.run.supervisor import supervise

    if args.watchdog_s <= 0:
        raise CliError(f"--watchdog-s must be positive, got {args.watchdog_s}")
    site = site_arg(args.site)  # every user mistake is refused here, once, not in a restart loop
    exposure_from_args(args)
    data = data_folder(args.data)
    _check_serial(args.serial)
    _check_bindable(args.host, args.port)
    _check_accounts(data, site.rooms)
    if args.keypad == "gpio":
        _keypad_pins(site)
    check_record(args)
    check_tls(args.tls), load_camera_file(args.camera_file)
    if args.no_supervisor:
        return _brain_worker(args, site, data)
    return supervise(_worker_argv(args, data), watchdog_s=args.watchdog_s)


def _worker_argv(args: argparse.Namespace, data: Path) -> list[str]:
    argv = [sys.executable, "-m", "rdbot", "brain", "--site", args.site, "--serial", args.serial,
            "--host", args.host, "--port", str(args.port), "--data", str(data), "--no-supervisor",
            *exposure_from_args(args).argv()]
    argv += ["--record", str(args.record), "--record-limits", args.record_limits] if args.record else []
    argv += ["--foxglove", str(args.foxglove), "--foxglove-host", args.foxglove_host] if args.foxglove else []
    argv += ["--tls", *map(str, args.tls)] if args.tls else []
    argv += ["--camera-file", str(args.camera_file)] if args.camera_file else []
    return argv + (["--virtual-base"] if args.virtual_base else []) + ["--keypad", args.keypad]


def _keypad_pins(site: Any) -> Any:
    """The keypad's pins, once this machine is known to have GPIO; a one-line CliError if not."""
    from rdbot.brain.pins import BrainPins
    from rdbot.run.gpio_keypad import KeypadUnavailable, default_factory

    try:
        pins = BrainPins.from_settings(site.brain_settings)
        default_factory()
    except (ValueError, KeypadUnavailable) as exc:
        raise CliError(f"--keypad gpio: {exc}") from None
    return pins


def _brain_worker(args: argparse.Namespace, site: Any, data: Path) -> int:
    """The supervised process: the brain's loop, saying ready to the supervisor once it serves."""
    import asyncio

    from rdbot.run.realtime import serve_brain
    from rdbot.run.supervisor import Heartbeat

    beat = Heartbeat.from_env()
    keypad = None
    if args.keypad == "gpio":
        from rdbot.run.gpio_keypad import GpioKeypad

        pins = _keypad_pins(site)
        keypad = lambda on_key: GpioKeypad(pins, on_key)  # noqa: E731 (built inside the brain's loop)
    link = _open_serial(args.serial)

    def ready(text: str) -> None:
        beat.ready()
        print(text, flush=True)

    recorder = None
    if args.record is not None or args.foxglove is not None:
        from rdbot.record.recorder import Recorder

        recorder = Recorder.for_brain(site)

    def started(service: Any) -> None:
        if recorder is not None:
            recorder.attach(service)
            start_recording(recorder, args, say)

    try:
        asyncio.run(serve_brain(site, link, data, host=args.host, port=args.port, heartbeat=beat,
                                simulation=args.virtual_base, exposure=exposure_from_args(args),
                                keypad=keypad, on_ready=ready, started=started, tls=check_tls(args.tls),
                                camera=load_camera_file(args.camera_file)))
    except OSError as exc:
        raise CliError(str(exc)) from None
    finally:
        if recorder is not None:
            recorder.close()
        link.close()
    return 0


def _check_serial(port: str) -> None:
    _open_serial(port).close()


def _check_bindable(host: str, port: int, *, any_port: bool = False) -> None:
    """Refuse a dashboard address that cannot be served, naming --host or --port as the one to change."""
    import socket

    lowest = 0 if any_port else 1
    if not lowest <= port < 65536:
        free = " (0 = any free port)" if any_port else ""
        raise CliError(f"--port must be {lowest}-65535{free}, got {port}")
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host, port))
    except OSError as exc:
        if isinstance(exc, socket.gaierror) or exc.errno == errno.EADDRNOTAVAIL:
            hint = "not an address of this machine? choose one with --host, e.g. 127.0.0.1 or 0.0.0.0"
        else:
            hint = "another program has the port? choose one with --port"
        why = exc.strerror or exc
        raise CliError(f"cannot serve the dashboard on {host}:{port}: {why} ({hint})") from None


def data_folder(path: Path | None) -> Path:
    """The --data folder (the default one if None), created if missing; a one-line CliError if it can't be."""
    folder = path if path is not None else default_data_dir()
    if folder.exists() and not folder.is_dir():
        raise CliError(f"--data {folder} is a file, not a folder: give a folder (it is created if missing)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"--data {folder}: cannot create the folder: {exc.strerror or exc}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CliError(f"--data {folder}: the folder is not writable by you: give another one")
    return folder


def _check_accounts(data: Path, rooms: Any) -> None:
    """Open the accounts once here, so that a damaged file is one error and not a worker's restart loop."""
    try:
        open_accounts(data, rooms)
    except (AccountError, OSError) as exc:
        raise CliError(f"--data {data}: {exc}") from None


def _check_writable(path: Path, option: str) -> None:
    """Refuse, before any work, an output file that could not be written at the end."""
    folder = path.parent
    if path.is_dir():
        raise CliError(f"{option} {path} is a folder: give a file path")
    if not folder.is_dir():
        raise CliError(f"{option} {path}: no folder {folder}: create it or choose another path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CliError(f"{option} {path}: cannot write in {folder}: choose another path")


def _check_speed(speed: float) -> None:
    if not (math.isfinite(speed) and speed > 0):
        raise CliError(f"--speed must be a positive number, got {speed}")


def _check_seconds(option: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise CliError(f"{option} must be a positive number of seconds, got {value}")


def _check_counts(args: argparse.Namespace, *names: str) -> None:
    for name in names:
        if getattr(args, name) < 0:
            raise CliError(f"--{name} must be 0 or more, got {getattr(args, name)}")


def _base(args: argparse.Namespace) -> int:
    from rdbot.base.simavr import FirmwareError
    from rdbot.protocol import LinkError
    from rdbot.run.virtual_base import run_virtual_base

    _check_speed(args.speed)
    _check_counts(args, "people", "seed")
    if args.duration is not None:
        _check_seconds("--duration", args.duration)
    if not args.brain_url.startswith(("http://", "https://")):
        raise CliError(f"--brain-url must be an http:// or https:// address, got {args.brain_url!r}")
    site = site_arg(args.site)
    link = _open_serial(args.serial)
    try:
        run_virtual_base(site, link, camera_url=args.brain_url.rstrip("/") + "/aruco",
                         camera_token=args.camera_token, seed=args.seed, people=args.people,
                         speed=args.speed, duration_s=args.duration, firmware=args.firmware,
                         on_ready=lambda s: print(s, flush=True))
    except LinkError as exc:
        raise CliError(f"the serial line failed: {exc}") from None
    except FirmwareError as exc:
        raise CliError(f"--firmware: {exc}") from None
    finally:
        link.close()
    return 0


def _register_null_modem(subparsers: Any) -> None:
    modem = subparsers.add_parser(
        "null-modem",
        help="two linked pseudo-terminals, a serial cable for machines without one (like socat pty pty)",
        description="Create two serial device paths linked like a crossed cable: what one end writes, "
        "the other reads. Print both paths, then relay until Ctrl+C. Give one path to `rdbot brain "
        "--serial`, the other to `rdbot base --serial`.",
    )
    modem.add_argument("--link", nargs=2, metavar=("PATH_A", "PATH_B"), type=Path, default=None,
                       help="also make these symlinks to the two ends, e.g. /tmp/ttyV0 /tmp/ttyV1")
    modem.set_defaults(run=_null_modem)


def _null_modem(args: argparse.Namespace) -> int:
    import signal

    from rdbot.run.nullmodem import NullModem

    try:
        modem = NullModem(tuple(args.link) if args.link else None)
    except OSError as exc:
        raise CliError(f"cannot create the null-modem: {exc}") from None
    signal.signal(signal.SIGTERM, lambda _signum, _frame: modem.close())  # `kill` removes the links too
    with modem:
        a, b = modem.paths
        print(f"null-modem: {a} <-> {b}", flush=True)
        print(f"  rdbot brain --serial {a}\n  rdbot base --serial {b}\n  stop with Ctrl+C", flush=True)
        modem.wait()
    return 0
