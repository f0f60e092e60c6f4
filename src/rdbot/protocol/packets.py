"""The two packets of the brain-base wire (SPEC §1): byte-exact values, CRC-8, typed errors."""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from typing import ClassVar

COMMAND_HEADER = 0xAA
TELEMETRY_HEADER = 0xBB
COMMAND_SIZE = 6
TELEMETRY_SIZE = 12
CRUISE_PWM = 180
BATTERY_UNKNOWN = 255

_COMMAND = struct.Struct("<BBi")  # header, action, int32 argument
_TELEMETRY = struct.Struct("<BBBBBhBBbB")  # header .. battery; the CRC byte follows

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


def _crc8_table() -> bytes:
    table = bytearray(256)
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x07) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table[byte] = crc
    return bytes(table)


CRC8_TABLE = _crc8_table()


def crc8(data: bytes) -> int:
    """CRC-8 with polynomial 0x07, initial value 0, no reflection, no final xor."""
    crc = 0
    for byte in data:
        crc = CRC8_TABLE[crc ^ byte]
    return crc


def _check_range(name: str, value: int, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} must be an integer in {low}..{high}, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} must be in {low}..{high}, got {value}")


def _check_frame(data: bytes, header: int, size: int, kind: str) -> None:
    if len(data) != size:
        raise LengthError(f"a {kind} packet is {size} bytes, got {len(data)}")
    if data[0] != header:
        raise HeaderError(f"a {kind} packet starts with 0x{header:02X}, got 0x{data[0]:02X}")


@dataclass(frozen=True, slots=True)
class Command:
    """Brain → base, 6 bytes: header 0xAA, action, int32 little-endian argument."""

    action: Action
    arg: int = 0

    HEADER: ClassVar[int] = COMMAND_HEADER
    SIZE: ClassVar[int] = COMMAND_SIZE

    def __post_init__(self) -> None:
        try:
            action = Action(self.action)
        except ValueError:
            raise ValueError(f"action must be one of 0..9, got {self.action!r}") from None
        object.__setattr__(self, "action", action)
        _check_range("arg", self.arg, INT32_MIN, INT32_MAX)

    def to_bytes(self) -> bytes:
        """The 6 bytes on the wire."""
        return _COMMAND.pack(COMMAND_HEADER, self.action, self.arg)

    @classmethod
    def from_bytes(cls, data: bytes) -> Command:
        """Parse exactly one 6-byte command; raises a `ProtocolError` subclass if invalid."""
        data = bytes(data)
        _check_frame(data, COMMAND_HEADER, COMMAND_SIZE, "command")
        _, action, arg = _COMMAND.unpack(data)
        if action not in _ACTIONS:
            raise UnknownActionError(f"command action must be 0..9, got {action}")
        return cls(_ACTIONS[action], arg)


_ACTIONS = {int(a): a for a in Action}
_EVENTS = {int(e): e for e in Event}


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
        try:
            event = Event(self.event)
        except ValueError:
            raise ValueError(f"event must be one of 0..2, got {self.event!r}") from None
        object.__setattr__(self, "event", event)
        _check_range("delta_cm", self.delta_cm, -128, 127)
        if self.battery != BATTERY_UNKNOWN:
            _check_range("battery", self.battery, 0, 100)

    def to_bytes(self) -> bytes:
        """The 12 bytes on the wire, CRC-8 last."""
        body = _TELEMETRY.pack(
            TELEMETRY_HEADER, self.left, self.right, self.front, self.back, self.imu_deg,
            self.button, self.event, self.delta_cm, self.battery,
        )
        return body + bytes((crc8(body),))

    @classmethod
    def from_bytes(cls, data: bytes) -> Telemetry:
        """Parse exactly one 12-byte telemetry packet; raises a `ProtocolError` subclass if invalid."""
        data = bytes(data)
        _check_frame(data, TELEMETRY_HEADER, TELEMETRY_SIZE, "telemetry")
        expected = crc8(data[:11])
        if data[11] != expected:
            raise ChecksumError(
                f"telemetry CRC-8 is 0x{expected:02X} for these bytes, packet says 0x{data[11]:02X}"
            )
        _, left, right, front, back, imu, button, event, delta, battery = _TELEMETRY.unpack(
            data[:11]
        )
        if button > 1:
            raise ProtocolError(f"telemetry button must be 0 or 1, got {button}")
        if event not in _EVENTS:
            raise ProtocolError(f"telemetry event must be 0..2, got {event}")
        if battery > 100 and battery != BATTERY_UNKNOWN:
            raise ProtocolError(f"telemetry battery must be 0..100 or 255, got {battery}")
        return cls(left, right, front, back, imu, button, _EVENTS[event], delta, battery)
