"""The brain-base wire, sans-I/O: packets, the stream decoder, and the links that carry bytes."""

from rdbot.protocol.decoder import Decoder, DecoderStats
from rdbot.protocol.links import DEFAULT_BAUD, Link, LinkError, PtyLink, SerialLink, pty_pair
from rdbot.protocol.memory_link import LineStats, LinkFaults, MemoryLink, memory_pair, parse_faults
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    COMMAND_SIZE,
    CRUISE_PWM,
    TELEMETRY_SIZE,
    Action,
    ChecksumError,
    Command,
    Event,
    FieldError,
    HeaderError,
    LengthError,
    ProtocolError,
    Telemetry,
    UnknownActionError,
    crc8,
)

__all__ = [
    "BATTERY_UNKNOWN",
    "COMMAND_SIZE",
    "CRUISE_PWM",
    "DEFAULT_BAUD",
    "TELEMETRY_SIZE",
    "Action",
    "ChecksumError",
    "Command",
    "Decoder",
    "DecoderStats",
    "Event",
    "FieldError",
    "HeaderError",
    "LengthError",
    "LineStats",
    "Link",
    "LinkError",
    "LinkFaults",
    "MemoryLink",
    "ProtocolError",
    "PtyLink",
    "SerialLink",
    "Telemetry",
    "UnknownActionError",
    "crc8",
    "memory_pair",
    "parse_faults",
    "pty_pair",
]
