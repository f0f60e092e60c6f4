"""The brain-base wire, sans-I/O: packets, the stream decoder, and the links that carry bytes."""

from rdbot._lazy import lazy_exports
from rdbot.protocol.decoder import Decoder, DecoderStats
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

# Loaded on first use: the links need pyserial and numpy, which `rdbot --help` should not wait for.
lazy_exports(__name__, {
    "links": ("DEFAULT_BAUD", "Link", "LinkError", "PtyLink", "SerialLink", "pty_pair"),
    "memory_link": ("LineStats", "LinkFaults", "MemoryLink", "memory_pair", "parse_faults"),
})
