"""Packets: round trips over every field's full range, and errors that say which field or rule."""

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.protocol import (
    Action,
    ChecksumError,
    Command,
    Decoder,
    Event,
    FieldError,
    HeaderError,
    LengthError,
    ProtocolError,
    Telemetry,
    UnknownActionError,
    crc8,
)

FAST = settings(max_examples=200, deadline=None)

commands = st.builds(Command, st.sampled_from(Action), st.integers(-(2**31), 2**31 - 1))
byte = st.integers(0, 255)
telemetries = st.builds(
    Telemetry, byte, byte, byte, byte, st.integers(-32768, 32767), st.integers(0, 1),
    st.sampled_from(Event), st.integers(-128, 127), st.one_of(st.integers(0, 100), st.just(255)),
)


@FAST
@given(commands)
def test_command_round_trip(command):
    data = command.to_bytes()
    assert len(data) == 6
    assert Command.from_bytes(data) == command


@FAST
@given(telemetries)
def test_telemetry_round_trip(packet):
    data = packet.to_bytes()
    assert len(data) == 12 and data[11] == crc8(data[:11])
    assert Telemetry.from_bytes(data) == packet


@FAST
@given(telemetries)
def test_decoded_telemetry_is_an_ordinary_frozen_value(packet):
    decoded = Decoder(Telemetry).feed(packet.to_bytes())[0]
    assert type(decoded) is Telemetry and type(decoded.event) is Event
    assert decoded == packet and hash(decoded) == hash(packet) and repr(decoded) == repr(packet)
    with pytest.raises(dataclasses.FrozenInstanceError):
        decoded.left = 1


def test_decoded_command_is_an_ordinary_frozen_value():
    decoded = Decoder(Command).feed(Command(Action.UNLOCK, 123456).to_bytes())[0]
    assert type(decoded) is Command and type(decoded.action) is Action
    assert decoded == Command(Action.UNLOCK, 123456)
    with pytest.raises(dataclasses.FrozenInstanceError):
        decoded.arg = 0


def test_actions_and_events_accept_their_numbers():
    assert Command(1, 180).action is Action.FWD
    assert Telemetry(0, 0, 0, 0, 0, 0, 2, 0, 0).event is Event.HATCH_OPENED


@pytest.mark.parametrize(
    ("field", "value"),
    [("left", 256), ("right", -1), ("front", 300), ("back", 1.5), ("imu_deg", 32768), ("imu_deg", -32769),
     ("button", 2), ("event", 3), ("delta_cm", 128), ("delta_cm", -129), ("battery", 101), ("battery", 255.0),
     ("button", True)],
)
def test_telemetry_out_of_range_names_the_field(field, value):
    values = {"left": 1, "right": 2, "front": 3, "back": 4, "imu_deg": 5, "button": 0, "event": 0,
              "delta_cm": 0, "battery": 50, field: value}
    with pytest.raises(ValueError, match=field):
        Telemetry(**values)


@pytest.mark.parametrize(("field", "value"), [("arg", 2**31), ("arg", -(2**31) - 1), ("arg", "5"),
                                              ("action", 10), ("action", "FWD"), ("action", True)])
def test_command_out_of_range_names_the_field(field, value):
    values = {"action": Action.STOP, "arg": 0, field: value}
    with pytest.raises(ValueError, match=field):
        Command(**values)


def test_range_errors_give_the_range():
    with pytest.raises(ValueError, match=r"0\.\.255"):
        Telemetry(256, 0, 0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(ValueError, match="255 \\(unknown\\)"):
        Telemetry(0, 0, 0, 0, 0, 0, 0, 0, 101)


GOOD = Telemetry(200, 200, 19, 200, -90, 1, Event.OBSTACLE, -3, 80).to_bytes()


@pytest.mark.parametrize(
    ("data", "error", "words"),
    [(GOOD[:11], LengthError, "12 bytes, got 11"), (GOOD + b"\0", LengthError, "got 13"),
     (b"", LengthError, "got 0"), (b"\xbc" + GOOD[1:], HeaderError, "0xBB, got 0xBC"),
     (GOOD[:11] + bytes([GOOD[11] ^ 0xFF]), ChecksumError, "CRC-8")],
)
def test_telemetry_from_bytes_says_what_is_wrong(data, error, words):
    with pytest.raises(error, match=words):
        Telemetry.from_bytes(data)


@pytest.mark.parametrize(
    ("offset", "value", "field"), [(7, 2, "button"), (8, 3, "event"), (10, 200, "battery")]
)
def test_telemetry_with_good_crc_but_bad_field_names_it(offset, value, field):
    body = bytearray(GOOD[:11])
    body[offset] = value
    with pytest.raises(FieldError, match=field):
        Telemetry.from_bytes(bytes(body) + bytes((crc8(body),)))


@pytest.mark.parametrize(
    ("data", "error", "words"),
    [(b"\xaa\x01\xb4\x00\x00", LengthError, "6 bytes, got 5"),
     (b"\xab\x01\xb4\x00\x00\x00", HeaderError, "0xAA"),
     (b"\xaa\x0a\x00\x00\x00\x00", UnknownActionError, "got 10")],
)
def test_command_from_bytes_says_what_is_wrong(data, error, words):
    with pytest.raises(error, match=words):
        Command.from_bytes(data)


def test_every_protocol_error_is_a_value_error():
    for error in (HeaderError, LengthError, ChecksumError, UnknownActionError, FieldError):
        assert issubclass(error, ProtocolError) and issubclass(error, ValueError)


@pytest.mark.parametrize("bit", range(8, 96))
def test_crc_rejects_every_single_bit_flip(bit):
    damaged = bytearray(GOOD)
    damaged[bit // 8] ^= 1 << (bit % 8)
    with pytest.raises(ChecksumError):
        Telemetry.from_bytes(bytes(damaged))


def test_crc8_check_value():
    assert crc8(b"123456789") == 0xF4  # the catalogued check value of CRC-8 (poly 0x07, init 0)


def test_from_bytes_accepts_any_bytes_like_object():
    assert Telemetry.from_bytes(bytearray(GOOD)) == Telemetry.from_bytes(memoryview(GOOD))
