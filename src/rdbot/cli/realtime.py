"""`rdbot brain`, `rdbot base`, `rdbot null-modem`: the robot's two halves on a serial line in real
time (rdbot.run.realtime, rdbot.run.supervisor), and the cable between them (rdbot.run.nullmodem)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rdbot.cli.camera import add_camera_file_option, load_camera_file
from rdbot.cli.certs import add_tls_option, check_tls
from rdbot.cli.errors import CliError
from rdbot.cli.options import (
    add_exposure_args,
    add_site,
    check_accounts,
    check_bindable,
    check_counts,
    check_seconds,
    check_speed,
    data_folder,
    exposure_from_args,
    open_serial,
    say,
    site_arg,
)
from rdbot.cli.recording import add_options as record_options
from rdbot.cli.recording import check as check_record
from rdbot.cli.recording import start as start_recording
from rdbot.web.accounts import default_data_dir


def register(subparsers: Any) -> None:
    """Add `rdbot brain`, `rdbot base` and `rdbot null-modem`."""
    _register_realtime(subparsers)
    _register_null_modem(subparsers)


def _register_realtime(subparsers: Any) -> None:
    brain = subparsers.add_parser(
        "brain",
        help="run the brain (missions, planning, dashboard) on a serial port, in real time",
        description="The ESP32's role: talks to the base over SERIAL, hosts the dashboard and the API. "
        "A supervisor restarts it if its loop hangs for --watchdog-s (the brain's 30 s watchdog); "
        "under systemd it notifies READY and WATCHDOG.",
    )
    add_site(brain)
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
    add_site(base)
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


def _brain(args: argparse.Namespace) -> int:
    from rdbot.run.supervisor import supervise

    if args.watchdog_s <= 0:
        raise CliError(f"--watchdog-s must be positive, got {args.watchdog_s}")
    if args.no_supervisor:
        return _brain_worker(args, *_checked(args))
    # every user mistake is refused by the supervisor, once, not in a restart loop
    return supervise(lambda: _forked_worker(args), watchdog_s=args.watchdog_s, checks=lambda: _checked(args))


def _checked(args: argparse.Namespace) -> tuple[Any, Path]:
    """The site and the data folder of `rdbot brain`, every option checked; a one-line CliError if not."""
    site = site_arg(args.site)
    exposure_from_args(args)
    data = data_folder(args.data)
    open_serial(args.serial).close()
    check_bindable(args.host, args.port)
    check_accounts(data, site.rooms)
    if args.keypad == "gpio":
        _keypad_pins(site)
    check_record(args)
    check_tls(args.tls), load_camera_file(args.camera_file)
    return site, data


def _forked_worker(args: argparse.Namespace) -> int:
    """The supervisor's worker, a fork of it: its libraries load while the supervisor checks the
    options (`_checked`, not again here), then the brain. A mistake met only here (the port taken
    meanwhile) is one line and status 2, as `rdbot.cli.main` has it."""
    import uvicorn  # noqa: F401  (loaded now, beside the checks; used by serve_brain)

    import rdbot.run.realtime  # noqa: F401
    import rdbot.web.app  # noqa: F401
    from rdbot.run.supervisor import wait_for_checks

    wait_for_checks()
    try:
        return _brain_worker(args, site_arg(args.site), data_folder(args.data))
    except CliError as exc:
        print(f"rdbot: error: {exc}", file=sys.stderr)
        return 2


def _keypad_pins(site: Any) -> Any:
    """The keypad's pins, once this machine is known to have GPIO; a one-line CliError if not."""
    from rdbot.run.gpio_keypad import KeypadUnavailable, keypad_pins

    try:
        return keypad_pins(site.brain_settings)
    except (ValueError, KeypadUnavailable) as exc:
        raise CliError(f"--keypad gpio: {exc}") from None


def _brain_worker(args: argparse.Namespace, site: Any, data: Path) -> int:
    """The supervised process (rdbot.run.realtime.run_brain_worker), recording if asked to."""
    from rdbot.run.realtime import run_brain_worker

    pins = _keypad_pins(site) if args.keypad == "gpio" else None
    link = open_serial(args.serial)
    recorder = None
    if args.record is not None or args.foxglove is not None:
        from rdbot.record.recorder import Recorder

        recorder = Recorder.for_brain(site)

    def started(service: Any) -> None:
        if recorder is not None:
            recorder.attach(service)
            start_recording(recorder, args, say)

    try:
        run_brain_worker(site, link, data, host=args.host, port=args.port, simulation=args.virtual_base,
                         exposure=exposure_from_args(args), keypad_pins=pins, tls=check_tls(args.tls),
                         camera=load_camera_file(args.camera_file), started=started)
    except OSError as exc:
        raise CliError(str(exc)) from None
    finally:
        if recorder is not None:
            recorder.close()
        link.close()
    return 0


def _base(args: argparse.Namespace) -> int:
    from rdbot.base.simavr import FirmwareError
    from rdbot.protocol import LinkError
    from rdbot.run.virtual_base import run_virtual_base

    check_speed(args.speed)
    check_counts(args, "people", "seed")
    if args.duration is not None:
        check_seconds("--duration", args.duration)
    if not args.brain_url.startswith(("http://", "https://")):
        raise CliError(f"--brain-url must be an http:// or https:// address, got {args.brain_url!r}")
    site = site_arg(args.site)
    link = open_serial(args.serial)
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
