"""The brain-base wire, sans-I/O: packets, the stream decoder, and the links that carry bytes."""

from rdbot.protocol.decoder import Decoder, DecoderStats
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    CRUISE_PWM,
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
    "CRUISE_PWM",
    "Action",
    "ChecksumError",
    "Command",
    "Decoder",
    "DecoderStats",
    "Event",
    "FieldError",
    "HeaderError",
    "LengthError",
    "ProtocolError",
    "Telemetry",
    "UnknownActionError",
    "crc8",
]
