"""The packets of the brain-base wire (SPEC §1): byte-exact values, CRC-8, typed errors, wire constants.

Each direction has two forms (docs/wire.md): the seed's (command 0xAA, 6 bytes, no checksum;
telemetry 0xBB with a per-packet distance delta) and the checked one (command 0xAC, 7 bytes,
CRC-8 last; telemetry 0xBC with a wrapping odometer). `Form` names them; a site picks the
brain's with `wire = "seed" | "checked"` in its [brain] table. The decoder's fast paths are
`rdbot.protocol._fast`; these classes are the values both build, and the rules they check.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from typing import ClassVar, TypeVar

COMMAND_HEADER = 0xAA
CHECKED_COMMAND_HEADER = 0xAC
TELEMETRY_HEADER = 0xBB
CHECKED_TELEMETRY_HEADER = 0xBC
COMMAND_SIZE = 6
CHECKED_COMMAND_SIZE = 7
TELEMETRY_SIZE = 12
CRUISE_PWM = 180
BATTERY_UNKNOWN = 255
NO_ECHO_CM = 200  # what a ranger reports when nothing answers (the sensor's maximum), cm
OBSTACLE_STOP_CM = 20  # the base stops going forward, and reports OBSTACLE, with the front below this
SIDE_STOP_CM = 6  # the base stops driving either way, and reports OBSTACLE, with a side below this
ODOMETER_MODULUS = 256  # the checked telemetry's odometer counts centimetres modulo this

_COMMAND = struct.Struct("<BBi")  # header, action, int32 argument
_TELEMETRY = struct.Struct("<BBBBBhBBbB")  # header .. battery, delta signed; the CRC byte follows
_CHECKED_TELEMETRY = struct.Struct("<BBBBBhBBBB")  # the same, byte 9 the unsigned odometer
_BODY_PAIRS = struct.Struct(">5HB")  # the 11 bytes before the CRC: five big-endian pairs and one byte

INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


class Form(enum.StrEnum):
    """The two forms of the wire: the seed's (no command checksum, telemetry deltas) and the checked."""

    SEED = "seed"
    CHECKED = "checked"


_CHECKED = Form.CHECKED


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


class LcdMessage(enum.IntEnum):
    """The argument of LCD_MSG: which of the base's texts to show (STARS + n: "Code: " and n stars)."""

    CODE_OK = 1
    CODE_WRONG = 2
    ENTER_CODE = 3
    READY = 4
    ENJOY = 5
    OBSTACLE = 6
    BATTERY_LOW = 7
    STARS = 100


LCD_MAX_STARS = 6  # STARS + 0 .. STARS + 6: a six-digit code typed so far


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
    """The CRC-8 (telemetry, checked command) does not match the bytes."""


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
# Two bytes at a time: CRC8_PAIRS[(crc ^ first) << 8 | second] is the CRC after both bytes.
CRC8_PAIRS = bytes(CRC8_TABLE[CRC8_TABLE[high] ^ low] for high in range(256) for low in range(256))


_CRC_BYTES = tuple(bytes((value,)) for value in range(256))
_pack_command = _COMMAND.pack
_unpack_command_pairs = struct.Struct(">3H").unpack  # the 6 bytes before the CRC as big-endian pairs


def crc8(data: bytes) -> int:
    """CRC-8 with polynomial 0x07, initial value 0, no reflection, no final xor."""
    crc = 0
    for byte in data:
        crc = CRC8_TABLE[crc ^ byte]
    return crc


def telemetry_bytes(left: int, right: int, front: int, back: int, imu_deg: int, button: int, event: int,
                    distance_cm: int, battery: int, *, checked: bool = False) -> bytes:
    """The 12 bytes of a telemetry packet, CRC-8 last, from fields the caller keeps in range.

    `distance_cm` is byte 9: the seed form's delta (int8), or with `checked` the 0xBC form's
    odometer (uint8). Only the byte widths are checked (`struct.error`); `Telemetry(...)` and
    `CheckedTelemetry(...)` check every field's range. A base that clamps its values (ours)
    encodes with this, as firmware would.
    """
    if checked:
        body = _CHECKED_TELEMETRY.pack(CHECKED_TELEMETRY_HEADER, left, right, front, back, imu_deg, button,
                                       event, distance_cm, battery)
    else:
        body = _TELEMETRY.pack(TELEMETRY_HEADER, left, right, front, back, imu_deg, button, event,
                               distance_cm, battery)
    p0, p1, p2, p3, p4, last = _BODY_PAIRS.unpack(body)
    pairs = CRC8_PAIRS  # two bytes of CRC a lookup, as the decoder checks it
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


def _check_crc(data: bytes, kind: str) -> None:
    if crc8(data[:-1]) != data[-1]:
        raise ChecksumError(
            f"{kind} CRC-8 is 0x{crc8(data[:-1]):02X} for these bytes, packet says 0x{data[-1]:02X}"
        )


@dataclass(frozen=True, slots=True)
class Command:
    """Brain → base: an action and its int32 argument, in either form (`to_bytes(form)`).

    Seed: 6 bytes, header 0xAA, action, int32 little-endian argument. Checked: 7 bytes, header
    0xAC, the same action and argument, CRC-8 over the first 6 last.
    """

    action: Action
    arg: int = 0

    HEADER: ClassVar[int] = COMMAND_HEADER
    SIZE: ClassVar[int] = COMMAND_SIZE
    CHECKED_HEADER: ClassVar[int] = CHECKED_COMMAND_HEADER
    CHECKED_SIZE: ClassVar[int] = CHECKED_COMMAND_SIZE

    def __post_init__(self) -> None:
        object.__setattr__(self, "action", _member(Action, "action", self.action))
        _check_range("arg", self.arg, INT32_MIN, INT32_MAX)

    def to_bytes(self, form: Form = Form.SEED) -> bytes:
        """The bytes on the wire: 6 in the seed form, 7 in the checked form."""
        if form is _CHECKED:
            body = _pack_command(CHECKED_COMMAND_HEADER, self.action, self.arg)
            p0, p1, p2 = _unpack_command_pairs(body)
            pairs = CRC8_PAIRS
            return body + _CRC_BYTES[pairs[pairs[pairs[p0] << 8 ^ p1] << 8 ^ p2]]
        return _pack_command(COMMAND_HEADER, self.action, self.arg)

    @classmethod
    def from_bytes(cls, data: bytes) -> Command:
        """Parse exactly one command of either form; raises a `ProtocolError` subclass if invalid."""
        data = bytes(data)
        if data[:1] == bytes((CHECKED_COMMAND_HEADER,)):
            _check_frame(data, CHECKED_COMMAND_HEADER, CHECKED_COMMAND_SIZE, "checked command")
            _check_crc(data, "checked command")
        else:
            _check_frame(data, COMMAND_HEADER, COMMAND_SIZE, "command")
        _, action, arg = _COMMAND.unpack_from(data)
        if action >= len(Action):
            raise UnknownActionError(f"command action must be 0..{len(Action) - 1}, got {action}")
        return cls(Action(action), arg)


def _check_sensors(packet: Telemetry | CheckedTelemetry) -> None:
    for name in ("left", "right", "front", "back"):
        _check_range(name, getattr(packet, name), 0, 255)
    _check_range("imu_deg", packet.imu_deg, -32768, 32767)
    _check_range("button", packet.button, 0, 1)
    object.__setattr__(packet, "event", _member(Event, "event", packet.event))
    battery = packet.battery
    if isinstance(battery, bool) or not isinstance(battery, int) or not (
        0 <= battery <= 100 or battery == BATTERY_UNKNOWN
    ):
        raise ValueError(f"battery must be a percentage 0..100 or 255 (unknown), got {battery!r}")


def _telemetry_field_problem(data: bytes) -> str | None:
    *_, button, event, _, battery = _CHECKED_TELEMETRY.unpack_from(data, 0)
    if button > 1:
        return f"telemetry button (byte 7) must be 0 or 1, got {button}"
    if event > 2:
        return f"telemetry event (byte 8) must be 0..2, got {event}"
    if battery > 100 and battery != BATTERY_UNKNOWN:
        return f"telemetry battery (byte 10) must be 0..100 or 255 (unknown), got {battery}"
    return None


def _parse_telemetry(data: bytes, header: int, layout: struct.Struct) -> tuple[int, ...]:
    data = bytes(data)
    _check_frame(data, header, TELEMETRY_SIZE, "telemetry")
    _check_crc(data, "telemetry")
    problem = _telemetry_field_problem(data)
    if problem:
        raise FieldError(problem)
    return layout.unpack_from(data)[1:]


@dataclass(frozen=True, slots=True)
class Telemetry:
    """Base → brain, seed form, 12 bytes: header 0xBB, distances (cm), IMU yaw (deg), button, event,
    Δ distance since the previous packet (cm), battery, CRC-8."""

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
        _check_sensors(self)
        _check_range("delta_cm", self.delta_cm, -128, 127)

    def to_bytes(self) -> bytes:
        """The 12 bytes on the wire, CRC-8 last."""
        return telemetry_bytes(self.left, self.right, self.front, self.back, self.imu_deg, self.button,
                               self.event, self.delta_cm, self.battery)

    @classmethod
    def from_bytes(cls, data: bytes) -> Telemetry:
        """Parse exactly one 12-byte 0xBB packet; raises a `ProtocolError` subclass if invalid."""
        return cls(*_parse_telemetry(data, TELEMETRY_HEADER, _TELEMETRY))


@dataclass(frozen=True, slots=True)
class CheckedTelemetry:
    """Base → brain, checked form, 12 bytes: the seed's packet with header 0xBC and, in byte 9, the
    base's odometer: its running signed sum of reported cm modulo 256 (see `odometer_step`)."""

    left: int
    right: int
    front: int
    back: int
    imu_deg: int
    button: int
    event: Event
    odometer_cm: int
    battery: int

    HEADER: ClassVar[int] = CHECKED_TELEMETRY_HEADER
    SIZE: ClassVar[int] = TELEMETRY_SIZE

    def __post_init__(self) -> None:
        _check_sensors(self)
        _check_range("odometer_cm", self.odometer_cm, 0, ODOMETER_MODULUS - 1)

    def to_bytes(self) -> bytes:
        """The 12 bytes on the wire, CRC-8 last."""
        return telemetry_bytes(self.left, self.right, self.front, self.back, self.imu_deg, self.button,
                               self.event, self.odometer_cm, self.battery, checked=True)

    @classmethod
    def from_bytes(cls, data: bytes) -> CheckedTelemetry:
        """Parse exactly one 12-byte 0xBC packet; raises a `ProtocolError` subclass if invalid."""
        return cls(*_parse_telemetry(data, CHECKED_TELEMETRY_HEADER, _CHECKED_TELEMETRY))


AnyTelemetry = Telemetry | CheckedTelemetry


def odometer_step(previous: int, current: int) -> int:
    """The signed cm between two odometer readings: ((current - previous + 128) mod 256) - 128.

    Exact for any run of lost packets over which the robot moved less than 1.28 m either way.
    """
    half = ODOMETER_MODULUS // 2
    return (current - previous + half) % ODOMETER_MODULUS - half
