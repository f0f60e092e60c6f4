"""The two packets of the brain-base wire (SPEC §1): byte-exact values, CRC-8, typed errors."""

from __future__ import annotations

import enum
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields
from typing import ClassVar, TypeVar

COMMAND_HEADER = 0xAA
TELEMETRY_HEADER = 0xBB
COMMAND_SIZE = 6
TELEMETRY_SIZE = 12
CRUISE_PWM = 180
BATTERY_UNKNOWN = 255

_COMMAND = struct.Struct("<BBi")  # header, action, int32 argument
_TELEMETRY = struct.Struct("<BBBBBhBBbB")  # header .. battery; the CRC byte follows
_TELEMETRY_PAIRS = struct.Struct(">6H")  # the 12 bytes as six big-endian byte pairs, for the CRC
_BODY_PAIRS = struct.Struct(">5HB")  # the 11 bytes before the CRC: five big-endian pairs and one byte

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


class Action(enum.IntEnum):
    """What the brain asks of the base (command byte 1)."""

    HEARTBEAT = 0
    FWD = 1
    BACK = 2
    LEFT = 3
    RIGHT = 4
    STOP = 5
    UNLOCK = 6
    OPEN_SERVO = 7
    CLOSE_SERVO = 8
    LCD_MSG = 9


class Event(enum.IntEnum):
    """What the base reports happened (telemetry byte 8)."""

    NONE = 0
    OBSTACLE = 1
    HATCH_OPENED = 2


class ProtocolError(ValueError):
    """Bytes that are not a valid packet; the subclass says which rule they broke."""


class HeaderError(ProtocolError):
    """The first byte is not the packet's header."""


class LengthError(ProtocolError):
    """The packet has the wrong number of bytes."""


class ChecksumError(ProtocolError):
    """The telemetry CRC-8 does not match the bytes."""


class UnknownActionError(ProtocolError):
    """The command's action byte names no known action."""


class FieldError(ProtocolError):
    """A telemetry field holds a value its range does not allow (button, event or battery)."""


def _crc8_table() -> bytes:
    table = bytearray(256)
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table[byte] = crc
    return bytes(table)


CRC8_TABLE = _crc8_table()
# Two bytes at a time: _CRC8_PAIRS[(crc ^ first) << 8 | second] is the CRC after both bytes.
_CRC8_PAIRS = bytes(CRC8_TABLE[CRC8_TABLE[high] ^ low] for high in range(256) for low in range(256))


def crc8(data: bytes) -> int:
    """CRC-8 with polynomial 0x07, initial value 0, no reflection, no final xor."""
    crc = 0
    for byte in data:
        crc = CRC8_TABLE[crc ^ byte]
    return crc


def telemetry_bytes(left: int, right: int, front: int, back: int, imu_deg: int, button: int, event: int,
                    delta_cm: int, battery: int) -> bytes:
    """The 12 bytes of a telemetry packet, CRC-8 last, from fields the caller keeps in range.

    Only the byte widths are checked (`struct.error`); `Telemetry(...)` checks every field's range.
    A base that clamps its values (ours) encodes with this, as firmware would.
    """
    body = _TELEMETRY.pack(
        TELEMETRY_HEADER, left, right, front, back, imu_deg, button, event, delta_cm, battery
    )
    p0, p1, p2, p3, p4, last = _BODY_PAIRS.unpack(body)
    pairs = _CRC8_PAIRS  # two bytes of CRC a lookup, as the decoder checks it
    crc = pairs[pairs[pairs[pairs[pairs[p0] << 8 ^ p1] << 8 ^ p2] << 8 ^ p3] << 8 ^ p4]
    return body + bytes((CRC8_TABLE[crc ^ last],))


def _check_range(name: str, value: int, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} must be an integer in {low}..{high}, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} must be in {low}..{high}, got {value}")


_E = TypeVar("_E", bound=enum.IntEnum)


def _member(kind: type[_E], name: str, value: object) -> _E:
    if isinstance(value, kind):
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        try:
            return kind(value)
        except ValueError:
            pass
    names = ", ".join(f"{m.value} {m.name}" for m in kind)
    raise ValueError(f"{name} must be one of {names}; got {value!r}")


def _check_frame(data: bytes, header: int, size: int, kind: str) -> None:
    if len(data) != size:
        raise LengthError(f"a {kind} packet is {size} bytes, got {len(data)}")
    if data[0] != header:
        raise HeaderError(f"a {kind} packet starts with 0x{header:02X}, got 0x{data[0]:02X}")


class _Reject(enum.Enum):
    """Why a framed candidate is not a packet (the decoder counts these)."""

    CRC = "crc"
    ACTION = "action"
    FIELD = "field"


@dataclass(frozen=True, slots=True)
class Command:
    """Brain → base, 6 bytes: header 0xAA, action, int32 little-endian argument."""

    action: Action
    arg: int = 0

    HEADER: ClassVar[int] = COMMAND_HEADER
    SIZE: ClassVar[int] = COMMAND_SIZE

    def __post_init__(self) -> None:
        object.__setattr__(self, "action", _member(Action, "action", self.action))
        _check_range("arg", self.arg, INT32_MIN, INT32_MAX)

    def to_bytes(self) -> bytes:
        """The 6 bytes on the wire."""
        return _COMMAND.pack(COMMAND_HEADER, self.action, self.arg)

    @classmethod
    def from_bytes(cls, data: bytes) -> Command:
        """Parse exactly one 6-byte command; raises a `ProtocolError` subclass if invalid."""
        data = bytes(data)
        _check_frame(data, COMMAND_HEADER, COMMAND_SIZE, "command")
        packets: list[Command] = []
        if _parse_commands(data, 0, 1, packets.append) is _Reject.ACTION:
            raise UnknownActionError(f"command action must be 0..9, got {data[1]}")
        return packets[0]


@dataclass(frozen=True, slots=True)
class Telemetry:
    """Base → brain, 12 bytes: distances (cm), IMU yaw (deg), button, event, Δ distance, battery, CRC."""

    left: int
    right: int
    front: int
    back: int
    imu_deg: int
    button: int
    event: Event
    delta_cm: int
    battery: int

    HEADER: ClassVar[int] = TELEMETRY_HEADER
    SIZE: ClassVar[int] = TELEMETRY_SIZE

    def __post_init__(self) -> None:
        for name in ("left", "right", "front", "back"):
            _check_range(name, getattr(self, name), 0, 255)
        _check_range("imu_deg", self.imu_deg, -32768, 32767)
        _check_range("button", self.button, 0, 1)
        object.__setattr__(self, "event", _member(Event, "event", self.event))
        _check_range("delta_cm", self.delta_cm, -128, 127)
        if isinstance(self.battery, bool) or not isinstance(self.battery, int) or not (
            0 <= self.battery <= 100 or self.battery == BATTERY_UNKNOWN
        ):
            raise ValueError(f"battery must be a percentage 0..100 or 255 (unknown), got {self.battery!r}")

    def to_bytes(self) -> bytes:
        """The 12 bytes on the wire, CRC-8 last."""
        return telemetry_bytes(self.left, self.right, self.front, self.back, self.imu_deg, self.button,
                               self.event, self.delta_cm, self.battery)

    @classmethod
    def from_bytes(cls, data: bytes) -> Telemetry:
        """Parse exactly one 12-byte telemetry packet; raises a `ProtocolError` subclass if invalid."""
        data = bytes(data)
        _check_frame(data, TELEMETRY_HEADER, TELEMETRY_SIZE, "telemetry")
        packets: list[Telemetry] = []
        reject = _parse_telemetries(data, 0, 1, packets.append)
        if reject is _Reject.CRC:
            raise ChecksumError(
                f"telemetry CRC-8 is 0x{crc8(data[:11]):02X} for these bytes, packet says 0x{data[11]:02X}"
            )
        if reject is _Reject.FIELD:
            raise FieldError(_telemetry_field_problem(data))
        return packets[0]




# The decoder's fast path. The bytes already bound every field but button, event and battery, so
# values are built without __post_init__: a twin class with the same slots and no frozen guard is
# filled by plain attribute stores, then becomes the real class (the layouts are identical, so
# `__class__` assignment is allowed and the result is an ordinary, immutable Command/Telemetry).
# `_parse_*(buf, start, count, append)` read `count` back-to-back candidates whose header bytes the
# caller has found at start, start + SIZE, ...; each packet goes to `append`, and the first
# candidate that is not a packet stops the run and is returned as its `_Reject` reason.

_ACTIONS = tuple(Action)
_EVENTS = tuple(Event)
_COMMAND_FIELDS = struct.Struct("<xBi")
_TELEMETRY_FIELDS = struct.Struct("<xBBBBhBBbBx")
_iter_commands = _COMMAND_FIELDS.iter_unpack
_iter_fields = _TELEMETRY_FIELDS.iter_unpack
_iter_pairs = _TELEMETRY_PAIRS.iter_unpack


class _CommandTwin:
    __slots__ = tuple(f.name for f in fields(Command))

    def __init__(self, action: Action, arg: int) -> None:
        self.action = action
        self.arg = arg
        self.__class__ = Command


class _TelemetryTwin:
    __slots__ = tuple(f.name for f in fields(Telemetry))

    def __init__(self, left: int, right: int, front: int, back: int, imu_deg: int, button: int,
                 event: Event, delta_cm: int, battery: int) -> None:
        self.left = left
        self.right = right
        self.front = front
        self.back = back
        self.imu_deg = imu_deg
        self.button = button
        self.event = event
        self.delta_cm = delta_cm
        self.battery = battery
        self.__class__ = Telemetry


def _parse_commands(buf: bytes, start: int, count: int, append: Callable[[Command], None]) -> _Reject | None:
    actions = _ACTIONS
    for action, arg in _iter_commands(buf[start : start + count * COMMAND_SIZE]):
        if action > 9:
            return _Reject.ACTION
        append(_CommandTwin(actions[action], arg))
    return None


def _parse_telemetries(
    buf: bytes, start: int, count: int, append: Callable[[Telemetry], None]
) -> _Reject | None:
    if count == 1:  # one packet, as a live line mostly brings: no slice, no iterators
        rows: Iterable[tuple[tuple[int, ...], tuple[int, ...]]] = (
            (_TELEMETRY_PAIRS.unpack_from(buf, start), _TELEMETRY_FIELDS.unpack_from(buf, start)),
        )
    else:
        data = buf[start : start + count * TELEMETRY_SIZE]
        rows = zip(_iter_pairs(data), _iter_fields(data), strict=True)
    pairs, events = _CRC8_PAIRS, _EVENTS
    for (p0, p1, p2, p3, p4, p5), fields_ in rows:
        # A CRC over the data followed by its own CRC is 0 (init 0, no final xor).
        if pairs[pairs[pairs[pairs[pairs[pairs[p0] << 8 ^ p1] << 8 ^ p2] << 8 ^ p3] << 8 ^ p4] << 8 ^ p5]:
            return _Reject.CRC
        left, right, front, back, imu, button, event, delta, battery = fields_
        if button > 1 or event > 2 or (battery > 100 and battery != BATTERY_UNKNOWN):
            return _Reject.FIELD
        append(_TelemetryTwin(left, right, front, back, imu, button, events[event], delta, battery))
    return None


def _telemetry_field_problem(data: bytes) -> str:
    *_, button, event, _, battery = _TELEMETRY.unpack_from(data, 0)
    if button > 1:
        return f"telemetry button (byte 7) must be 0 or 1, got {button}"
    if event > 2:
        return f"telemetry event (byte 8) must be 0..2, got {event}"
    return f"telemetry battery (byte 10) must be 0..100 or 255 (unknown), got {battery}"
