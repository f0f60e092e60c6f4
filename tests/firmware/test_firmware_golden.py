"""The firmware's codec against the golden vectors (every vector in the file, whatever its section),
and the checked forms (0xAC commands, 0xBC telemetry) against bytes made with rdbot.protocol's CRC-8."""

from __future__ import annotations

import json
import struct
from importlib import resources

import pytest

from rdbot.base.firmware import FirmwareCodec
from rdbot.protocol import Action, Command
from rdbot.protocol.packets import crc8

VECTORS = json.loads(resources.files("rdbot.protocol").joinpath("golden_vectors.json").read_text("utf-8"))
ALL = [(section, vector) for section, items in VECTORS.items() if isinstance(items, list)
       for vector in items if isinstance(vector, dict) and "hex" in vector]
COMMANDS = [v for _, v in ALL if bytes.fromhex(v["hex"])[:1] in (b"\xaa", b"\xac")]
TELEMETRY = [v for _, v in ALL if bytes.fromhex(v["hex"])[:1] in (b"\xbb", b"\xbc") and "error" not in v]
DISTANCE_NAMES = ("delta_cm", "odometer", "odometer_cm", "odo", "odo_cm")  # byte 9, by form


def _name(vector: dict) -> str:
    return vector.get("name", vector["hex"])


def test_the_file_has_vectors_for_the_firmware():
    assert len(COMMANDS) >= 10 and len(TELEMETRY) >= 10


@pytest.mark.parametrize("vector", COMMANDS, ids=_name)
def test_command_vector_is_decoded_as_the_file_says(library, vector):
    codec = FirmwareCodec(library)
    data = bytes.fromhex(vector["hex"])
    decoded = codec.decode(data)
    if "error" in vector:
        assert decoded == [] and codec.stats.packets == 0, "an invalid command is never a packet"
        return
    assert decoded == [(Command(Action(vector["action"]), vector["arg"]), data[0] == 0xAC)]
    assert codec.stats.packets == 1 and codec.stats.dropped_bytes == 0


@pytest.mark.parametrize("vector", TELEMETRY, ids=_name)
def test_telemetry_vector_is_encoded_byte_for_byte(library, vector):
    data = bytes.fromhex(vector["hex"])
    names = [n for n in DISTANCE_NAMES if n in vector]
    distance = vector[names[0]] if names else data[9]
    fields = (vector["left"], vector["right"], vector["front"], vector["back"], vector["imu_deg"],
              vector["button"], vector["event"], distance, vector["battery"])
    assert FirmwareCodec(library).telemetry(*fields, checked=data[0] == 0xBC) == data


def test_crc8_matches_the_python_one_on_every_byte_value_and_length(library):
    codec = FirmwareCodec(library)
    for length in range(12):
        data = bytes((i * 37 + length * 11) & 0xFF for i in range(length))
        assert codec.crc8(data) == crc8(data)
    for value in range(256):
        assert codec.crc8(bytes([value])) == crc8(bytes([value]))


def checked(action: int, arg: int) -> bytes:
    """A 0xAC command as WIRE-CHECKED pins it: header, action, int32 LE, CRC-8 over bytes 0-5."""
    body = struct.pack("<BBi", 0xAC, action, arg)
    return body + bytes([crc8(body)])


@pytest.mark.parametrize("action, arg", [(0, 0), (1, 180), (4, 90), (6, 999_999), (9, 105),
                                         (2, -(2**31)), (3, 2**31 - 1)])
def test_a_checked_command_is_decoded(library, action, arg):
    codec = FirmwareCodec(library)
    assert codec.decode(checked(action, arg)) == [(Command(Action(action), arg), True)]


def test_a_checked_command_with_a_bad_crc_is_dropped_counted_and_the_scan_resumes(library):
    good = checked(1, 120)
    failures = 0
    for bit in range(8, 8 * 7):  # bits 0-7, a flipped header, make garbage, not a checked candidate
        codec = FirmwareCodec(library)
        corrupt = bytearray(good)
        corrupt[bit // 8] ^= 1 << (bit % 8)
        stream = bytes(corrupt) + bytes.fromhex("aa 00 00 00 00 00") + checked(5, 0)
        commands = codec.decode(stream)
        assert commands[-2:] == [(Command(Action.HEARTBEAT, 0), False), (Command(Action.STOP, 0), True)], bit
        failures += codec.stats.crc_failures
    assert failures >= 8 * 6


def test_after_a_valid_checked_command_the_seed_form_is_refused_until_restart(library):
    codec = FirmwareCodec(library)
    seed = bytes.fromhex("aa 01 00 00 00 00")  # FWD
    stream = seed + bytes.fromhex("ac 05 00 00 00 00 00") + seed + checked(5, 0) + seed + b"\xaa\x0c" + seed
    fwd = (Command(Action.FWD, 0), False)
    assert codec.decode(stream) == [fwd, fwd, (Command(Action.STOP, 0), True)]  # a failed CRC latches nothing
    stats = codec.stats
    assert (stats.seed_refused, stats.crc_failures, stats.unknown_actions) == (2, 1, 1)
    assert FirmwareCodec(library).decode(seed) == [(Command(Action.FWD, 0), False)]  # a restarted one


def test_a_checked_packet_hiding_a_seed_packet_gives_the_seed_packet_after_its_crc_fails(library):
    codec = FirmwareCodec(library)
    stream = bytes.fromhex("ac aa 05 00 00 00 00") + b"\x00"  # the CRC byte is wrong; aa 05 .. is a STOP
    assert codec.decode(stream) == [(Command(Action.STOP, 0), False)]
    assert codec.stats.crc_failures == 1 and codec.stats.dropped_bytes == 2  # the 0xAC and the last 00


def test_a_checked_unknown_action_with_a_good_crc_is_counted_not_acted_on(library):
    codec = FirmwareCodec(library)
    body = struct.pack("<BBi", 0xAC, 10, 0)
    assert codec.decode(body + bytes([crc8(body)])) == []
    assert codec.stats.unknown_actions == 1


def test_lcd_table_and_battery_match_the_python_base(library):
    from rdbot.base import BaseConfig
    from rdbot.base.controller import LCD_MESSAGES
    from rdbot.base.fixed import Fixed, battery_percent
    from rdbot.protocol import LCD_MAX_STARS, LcdMessage

    codec = FirmwareCodec(library)
    for message_id in range(-2, 260):
        expected = LCD_MESSAGES.get(message_id)
        if expected is None and 0 <= message_id - LcdMessage.STARS <= LCD_MAX_STARS:
            stars = "*" * (message_id - LcdMessage.STARS)
            expected = (LCD_MESSAGES[LcdMessage.ENTER_CODE][0], "Code: " + stars)
        wanted = None if expected is None else tuple(line.ljust(16) for line in expected)
        assert codec.lcd_message(message_id) == wanted, message_id
    fixed = Fixed.of(BaseConfig())
    for adc in range(1024):
        python = battery_percent(adc, fixed)
        assert codec.battery_percent(adc) == (255 if python is None else python), adc
