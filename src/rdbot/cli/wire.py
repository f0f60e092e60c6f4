"""`rdbot wire`: decode a capture of the serial line; encode commands and telemetry as hex."""

from __future__ import annotations

import argparse
import enum
import json
import sys
from pathlib import Path
from typing import TypeVar

from rdbot.cli.errors import CliError
from rdbot.protocol.capture import CaptureError, NotHexError, capture_bytes, decode_capture
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    NO_ECHO_CM,
    Action,
    Command,
    Event,
    Form,
    Telemetry,
)

_E = TypeVar("_E", bound=enum.IntEnum)
_TELEMETRY_OPTIONS = ("left", "right", "front", "back", "imu", "button", "delta", "battery")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `rdbot wire decode | encode | encode-telemetry`."""
    wire = subparsers.add_parser(
        "wire", help="decode and encode the brain-base wire (SPEC §1)",
        description="Read a capture of the brain-base serial line, or write packets as hex.",
    )
    commands = wire.add_subparsers(title="wire commands", metavar="WIRE_COMMAND", required=True)

    decode = commands.add_parser(
        "decode", help="one JSON line per packet in a capture, then a summary line",
        description="Decode a capture (hex text or raw bytes, detected automatically): one JSON line "
        "per packet in stream order, then a summary of what the decoders dropped. Text that looks "
        "like hex but has a token that is not is refused, naming it: give --format to force either. "
        "A recording (.mcap, `--record`) is decoded from its two wire channels, each packet with its time.",
    )
    decode.add_argument("file", nargs="?", default="-", metavar="FILE",
                        help="capture file or MCAP recording (default: stdin)")
    decode.add_argument(
        "--format", choices=("auto", "hex", "raw"), default="auto",
        help="hex text, raw bytes, or auto: hex when the capture is printable text (default %(default)s)",
    )
    decode.add_argument(
        "--kind", choices=("both", "telemetry", "command"), default="both",
        help="packets to look for (default both; with both, commands inside telemetry are ignored)",
    )
    decode.set_defaults(run=_run_decode)

    encode = commands.add_parser(
        "encode", help="a command packet in hex, e.g. `rdbot wire encode FWD 180`",
        description="Print the command packet in hex: the seed's 6 bytes (0xAA), or with --checked "
        "the checked 7 bytes (0xAC, CRC-8 last).",
    )
    encode.add_argument("--checked", action="store_true", help="the checked form, 0xAC with a CRC-8")
    encode.add_argument(
        "action", metavar="ACTION", help="name (any case) or number: " + ", ".join(a.name for a in Action)
    )
    encode.add_argument("arg", metavar="ARG", nargs="?", default="0", help="int32 argument (default 0)")
    encode.set_defaults(run=_run_encode)

    telemetry = commands.add_parser(
        "encode-telemetry", help="a telemetry packet in hex",
        description="Print the 12-byte telemetry packet (CRC-8 included) in hex.",
    )
    for side in ("left", "right", "front", "back"):
        telemetry.add_argument(f"--{side}", default=str(NO_ECHO_CM),
                               help=f"cm, 0..255 (default {NO_ECHO_CM}: no echo)")
    telemetry.add_argument("--imu", default="0", help="IMU yaw, whole degrees, int16 (default 0)")
    telemetry.add_argument("--button", default="0", help="tray button 0 or 1 (default 0)")
    telemetry.add_argument("--event", default="NONE",
                           help="NONE, OBSTACLE, HATCH_OPENED or 0..2 (default %(default)s)")
    telemetry.add_argument("--delta", default="0", help="cm since the last packet, int8 (default 0)")
    telemetry.add_argument(
        "--battery", default=str(BATTERY_UNKNOWN), help="percent 0..100, 255 unknown (default 255)"
    )
    telemetry.set_defaults(run=_run_encode_telemetry)


def _run_decode(args: argparse.Namespace) -> int:
    raw = _read_capture(args.file)
    if raw.startswith(b"\x89MCAP0\r\n"):  # a recording (rdbot ... --record): its wire channels
        from rdbot.cli.replay import open_recording
        from rdbot.record.wire import TOPICS, decode_recording

        if args.file == "-":
            raise CliError("an MCAP recording must be given as a file, not on standard input")
        recording = open_recording(Path(args.file), TOPICS)
        sys.stdout.write(decode_recording(recording, args.file, args.kind))
        return 0
    try:
        data, form = capture_bytes(raw, args.format)
    except NotHexError as exc:
        raise CliError(f"{exc} (give --format raw to decode the file as raw bytes)") from None
    except CaptureError as exc:
        raise CliError(str(exc)) from None
    records, summary = decode_capture(data, args.kind, form)
    out = [json.dumps(fields) for fields in [*records, {"summary": summary}]]
    sys.stdout.write("\n".join(out) + "\n")
    return 0


def _read_capture(path: str) -> bytes:
    if path == "-":
        return sys.stdin.buffer.read()
    try:
        with open(path, "rb") as file:
            return file.read()
    except OSError as exc:
        raise CliError(f"cannot read capture {path}: {exc.strerror}") from None


def _run_encode(args: argparse.Namespace) -> int:
    action = _member(Action, "action", args.action)
    arg = _integer("ARG", args.arg)
    try:
        command = Command(action, arg)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    print(command.to_bytes(Form.CHECKED if args.checked else Form.SEED).hex(" "))
    return 0


def _run_encode_telemetry(args: argparse.Namespace) -> int:
    values = {name: _integer(f"--{name}", getattr(args, name)) for name in _TELEMETRY_OPTIONS}
    try:
        packet = Telemetry(
            values["left"], values["right"], values["front"], values["back"], values["imu"], values["button"],
            _member(Event, "event", args.event), values["delta"], values["battery"],
        )
    except ValueError as exc:
        raise CliError(str(exc).replace("imu_deg", "--imu").replace("delta_cm", "--delta")) from None
    print(packet.to_bytes().hex(" "))
    return 0


def _member(kind: type[_E], name: str, text: str) -> _E:
    """An enum member from its name (any case) or its number."""
    by_name = {member.name: member for member in kind}
    member = by_name.get(text.strip().upper())
    if member is not None:
        return member
    try:
        return kind(int(text))
    except ValueError:
        choices = ", ".join(f"{m.name} ({m.value})" for m in kind)
        raise CliError(f"unknown {name} {text!r}: expected one of {choices}") from None


def _integer(name: str, text: str) -> int:
    """Decimal (leading zeros allowed), or 0x / 0o / 0b prefixed."""
    for base in (10, 0):
        try:
            return int(text, base)
        except ValueError:
            continue
    raise CliError(f"{name} must be an integer such as 180, -90 or 0x1F, got {text!r}")
