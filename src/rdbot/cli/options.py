"""The options several commands share (`--site`, `--data`, `--host`/`--port`, `--allowed-host`/`--proxy`,
`--camera`, counts and durations) and their one-line checks, made before any work."""

from __future__ import annotations

import argparse
import errno
import math
import os
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError
from rdbot.web.accounts import AccountError, DataFolderError, open_accounts
from rdbot.web.accounts import data_folder as _data_folder
from rdbot.web.serving import Exposure, allowed_host, proxy_addresses


def add_site(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--site", default="floor-f",
                        help="a site file or a shipped site name (default %(default)s)")


def add_camera_mode(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--camera", choices=("geometric", "frames"), default="geometric",
                        help="the simulated phone camera: the geometric shortcut (default), or rendered "
                        "frames read by the real detector (OpenCV; slower)")


def add_exposure_args(parser: argparse.ArgumentParser) -> None:
    """Add `--allowed-host NAME` (repeatable) and `--proxy ADDR`."""
    parser.add_argument(
        "--allowed-host", action="append", default=[], metavar="NAME",
        help="also answer requests for this host name or address (repeatable; '*.example.org' for a "
        "domain, '*' for any). Answered anyway: the served address, localhost, this machine's names")
    parser.add_argument(
        "--proxy", default=None, metavar="ADDR",
        help="the reverse proxy in front (its address, or several separated by commas): believe its "
        "X-Forwarded-For/-Proto headers. Default: believe no such header")


def exposure_from_args(args: argparse.Namespace) -> Exposure:
    """The Exposure of parsed `--allowed-host` and `--proxy`; a one-line CliError naming a bad one."""
    try:
        hosts = tuple(allowed_host(name) for name in args.allowed_host)
    except ValueError as exc:
        raise CliError(f"--allowed-host {exc}") from None
    try:
        proxy = proxy_addresses(args.proxy) if args.proxy is not None else None
    except ValueError as exc:
        raise CliError(f"--proxy {exc}") from None
    return Exposure(hosts, proxy)


def say(text: str) -> None:
    """Print a line at once (the user is watching a long-running command)."""
    print(text, flush=True)


def site_arg(name: str) -> Any:
    """The site named by a --site argument (a file or a shipped name); a one-line CliError if not."""
    from rdbot.sites import SiteError, resolve_site

    try:
        return resolve_site(name)
    except (SiteError, OSError, ValueError) as exc:
        raise CliError(str(exc)) from None


def rooms(site: Any, text: str, option: str) -> tuple[str, ...]:
    """The site's rooms named, separated by commas, in `text` (any case); a CliError naming `option`."""
    from rdbot.sites.spelling import room_spelling  # rdbot.sites loads numpy: not for `--help`

    named = tuple(room_spelling(site.rooms, r) for r in text.split(",") if r.strip())
    unknown = [r.strip() for r in named if r not in site.rooms]
    if unknown or not named:
        known = ", ".join(site.rooms)
        raise CliError(f"{option}: unknown room(s) {', '.join(unknown) or '(none given)'}; "
                       f"{site.name} has {known}")
    return named


def open_serial(port: str) -> Any:
    """The serial link on `port`; a one-line CliError if it cannot be opened."""
    from rdbot.protocol import LinkError, SerialLink

    try:
        return SerialLink.open(port)
    except LinkError as exc:
        raise CliError(str(exc)) from None


def check_bindable(host: str, port: int, *, any_port: bool = False) -> None:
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
    try:
        return _data_folder(path)
    except DataFolderError as exc:
        raise CliError(f"--data {exc}") from None


def check_accounts(data: Path, site_rooms: Any) -> None:
    """Open the accounts once here, so that a damaged file is one error and not a worker's restart loop."""
    try:
        open_accounts(data, site_rooms)
    except (AccountError, OSError) as exc:
        raise CliError(f"--data {data}: {exc}") from None


def check_writable(path: Path, option: str) -> None:
    """Refuse, before any work, an output file that could not be written at the end."""
    folder = path.parent
    if path.is_dir():
        raise CliError(f"{option} {path} is a folder: give a file path")
    if not folder.is_dir():
        raise CliError(f"{option} {path}: no folder {folder}: create it or choose another path")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CliError(f"{option} {path}: cannot write in {folder}: choose another path")


def check_speed(speed: float) -> None:
    if not (math.isfinite(speed) and speed > 0):
        raise CliError(f"--speed must be a positive number, got {speed}")


def check_seconds(option: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise CliError(f"{option} must be a positive number of seconds, got {value}")


def check_counts(args: argparse.Namespace, *names: str) -> None:
    for name in names:
        if getattr(args, name) < 0:
            raise CliError(f"--{name} must be 0 or more, got {getattr(args, name)}")
