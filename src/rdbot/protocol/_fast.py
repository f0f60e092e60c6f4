"""The decoder's fast paths: runs of back-to-back packets of one form parsed in one call.

This is where the wire's speed lives, fenced off from the values it builds (`packets`): the bytes
already bound every field but the action, button, event and battery, so values are made by
`rdbot.unchecked` constructors, and CRCs are checked two bytes a lookup (a CRC over the data
followed by its own CRC is 0: init 0, no final xor). `Decoder` is the only caller.

Each parser is `parse(buf, start, count, append) -> Reject | None`: it reads `count`
back-to-back candidates of its form whose header bytes the caller found at start, start + size,
...; each packet goes to `append`, and the first candidate that is not a packet stops the run
and is returned as its `Reject` reason. `FRAMES` is the table the decoder scans with.
"""

from __future__ import annotations

import enum
import struct
from collections.abc import Callable, Iterable
from typing import NamedTuple

from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    CHECKED_COMMAND_HEADER,
    CHECKED_COMMAND_SIZE,
    CHECKED_TELEMETRY_HEADER,
    COMMAND_HEADER,
    COMMAND_SIZE,
    CRC8_PAIRS,
    CRC8_TABLE,
    TELEMETRY_HEADER,
    TELEMETRY_SIZE,
    Action,
    CheckedTelemetry,
    Command,
    Event,
    Form,
    Telemetry,
)
from rdbot.unchecked import unchecked


class Reject(enum.Enum):
    """Why a framed candidate is not a packet (the decoder counts these)."""

    CRC = "crc"
    ACTION = "action"
    FIELD = "field"
    SEED = "seed"  # a valid seed-form packet, refused by a latched decoder (`refusing`)


Parser = Callable[[bytes, int, int, Callable[..., None]], "Reject | None"]


class Frame(NamedTuple):
    """One form of one direction: its header byte, size, name and parser."""

    header: int
    size: int
    form: Form
    parse: Parser


_ACTIONS = tuple(Action)
_LAST_ACTION = len(_ACTIONS) - 1
_EVENTS = tuple(Event)
_new_command = unchecked(Command)
_new_telemetry = unchecked(Telemetry)
_new_checked_telemetry = unchecked(CheckedTelemetry)

_COMMAND_FIELDS = struct.Struct("<xBi")
_CHECKED_COMMAND_FIELDS = struct.Struct("<xBix")
_CHECKED_COMMAND_PAIRS = struct.Struct(">3HB")  # the 7 bytes: three big-endian pairs and the CRC
_CHECKED_PAIRS_ITER = _CHECKED_COMMAND_PAIRS.iter_unpack
_CHECKED_FIELDS_ITER = _CHECKED_COMMAND_FIELDS.iter_unpack
_TELEMETRY_PAIRS = struct.Struct(">6H")  # the 12 bytes as six big-endian byte pairs, for the CRC
_TELEMETRY_FIELDS = struct.Struct("<xBBBBhBBbBx")
_CHECKED_TELEMETRY_FIELDS = struct.Struct("<xBBBBhBBBBx")


def parse_commands(buf: bytes, start: int, count: int, append: Callable[[Command], None]) -> Reject | None:
    """Seed commands (0xAA, 6 bytes): only the action can be wrong."""
    actions, new = _ACTIONS, _new_command
    for action, arg in _COMMAND_FIELDS.iter_unpack(buf[start : start + count * COMMAND_SIZE]):
        if action > _LAST_ACTION:
            return Reject.ACTION
        append(new(actions[action], arg))
    return None


def parse_checked_commands(
    buf: bytes, start: int, count: int, append: Callable[[Command], None]
) -> Reject | None:
    """Checked commands (0xAC, 7 bytes): the CRC first, then the action."""
    data = buf[start : start + count * CHECKED_COMMAND_SIZE]
    actions, new, pairs, table = _ACTIONS, _new_command, CRC8_PAIRS, CRC8_TABLE
    rows = zip(_CHECKED_PAIRS_ITER(data), _CHECKED_FIELDS_ITER(data), strict=True)
    for (p0, p1, p2, crc), (action, arg) in rows:
        if table[pairs[pairs[pairs[p0] << 8 ^ p1] << 8 ^ p2] ^ crc]:
            return Reject.CRC
        if action > _LAST_ACTION:
            return Reject.ACTION
        append(new(actions[action], arg))
    return None


def _telemetry_parser(fields_layout: struct.Struct, new: Callable[..., object]) -> Parser:
    """A parser of 12-byte telemetry whose fields are `fields_layout` (the forms differ in byte 9)."""
    pairs_layout = _TELEMETRY_PAIRS
    unpack_pairs, unpack_fields = pairs_layout.unpack_from, fields_layout.unpack_from
    iter_pairs, iter_fields = pairs_layout.iter_unpack, fields_layout.iter_unpack

    def parse(buf: bytes, start: int, count: int, append: Callable[..., None]) -> Reject | None:
        if count == 1:  # one packet, as a live line mostly brings: no slice, no iterators
            rows: Iterable[tuple[tuple[int, ...], tuple[int, ...]]] = (
                (unpack_pairs(buf, start), unpack_fields(buf, start)),
            )
        else:
            data = buf[start : start + count * TELEMETRY_SIZE]
            rows = zip(iter_pairs(data), iter_fields(data), strict=True)
        pairs, events = CRC8_PAIRS, _EVENTS
        for (p0, p1, p2, p3, p4, p5), (left, right, front, back, imu, button, event, ninth, battery) in rows:
            if pairs[pairs[pairs[pairs[pairs[pairs[p0] << 8 ^ p1] << 8 ^ p2] << 8 ^ p3] << 8 ^ p4] << 8 ^ p5]:
                return Reject.CRC
            if button > 1 or event > 2 or (battery > 100 and battery != BATTERY_UNKNOWN):
                return Reject.FIELD
            append(new(left, right, front, back, imu, button, events[event], ninth, battery))
        return None

    return parse


def refusing(frame: Frame) -> Frame:
    """`frame` refused: a candidate it would reject keeps its reason, a valid one is `Reject.SEED`."""
    parse = frame.parse

    def refuse(buf: bytes, start: int, count: int, append: Callable[..., None]) -> Reject | None:
        return parse(buf, start, 1, [].append) or Reject.SEED

    return frame._replace(parse=refuse)


parse_telemetries = _telemetry_parser(_TELEMETRY_FIELDS, _new_telemetry)
parse_checked_telemetries = _telemetry_parser(_CHECKED_TELEMETRY_FIELDS, _new_checked_telemetry)

FRAMES: dict[type, tuple[Frame, ...]] = {
    Command: (
        Frame(COMMAND_HEADER, COMMAND_SIZE, Form.SEED, parse_commands),
        Frame(CHECKED_COMMAND_HEADER, CHECKED_COMMAND_SIZE, Form.CHECKED, parse_checked_commands),
    ),
    Telemetry: (
        Frame(TELEMETRY_HEADER, TELEMETRY_SIZE, Form.SEED, parse_telemetries),
        Frame(CHECKED_TELEMETRY_HEADER, TELEMETRY_SIZE, Form.CHECKED, parse_checked_telemetries),
    ),
}
