"""The brain-base wire, sans-I/O: packets, the stream decoder, and the links that carry bytes."""

from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    CRUISE_PWM,
    Action,
    ChecksumError,
    Command,
    Event,
    HeaderError,
    LengthError,
    ProtocolError,
    Telemetry,
    UnknownActionError,
    crc8,
)

__all__ = [
    "BATTERY_UNKNOWN",
    "CRUISE_PWM",
    "Action",
    "ChecksumError",
    "Command",
    "Event",
    "HeaderError",
    "LengthError",
    "ProtocolError",
    "Telemetry",
    "UnknownActionError",
    "crc8",
]
