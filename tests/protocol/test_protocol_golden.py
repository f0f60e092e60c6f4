"""The golden vectors (src/rdbot/protocol/golden_vectors.json) hold both ways, with independent checks."""

import json
from importlib import resources

import pytest

import rdbot.protocol as wire
from rdbot.protocol import Action, CheckedTelemetry, Command, Event, Form, Telemetry, odometer_step

VECTORS = json.loads(resources.files("rdbot.protocol").joinpath("golden_vectors.json").read_text("utf-8"))
TELEMETRY_FIELDS = ("left", "right", "front", "back", "imu_deg", "button", "event", "delta_cm", "battery")
CHECKED_FIELDS = (*TELEMETRY_FIELDS[:7], "odometer_cm", "battery")
KINDS = {"telemetry": Telemetry, "checked_telemetry": CheckedTelemetry, "command": Command}
DECODERS = {"telemetry": Telemetry, "checked_telemetry": Telemetry, "command": Command}


def crc_by_long_division(data: bytes) -> int:
    """CRC-8 (x^8 + x^2 + x + 1) as the remainder of a GF(2) division: no table, no shared code."""
    remainder = int.from_bytes(data, "big") << 8
    for bit in range(remainder.bit_length() - 1, 7, -1):
        if remainder >> bit & 1:
            remainder ^= 0x107 << (bit - 8)
    return remainder


def test_the_file_documents_its_format_and_has_enough_vectors():
    assert "CRC-8" in " ".join(VECTORS["_comment"])
    assert len(VECTORS["command"]) + len(VECTORS["telemetry"]) >= 30
    assert len(VECTORS["checked_command"]) >= 14 and len(VECTORS["checked_telemetry"]) >= 10


def test_every_action_and_event_and_every_edge_is_covered():
    assert {v["action"] for v in VECTORS["command"]} == {int(a) for a in Action}
    assert {v["event"] for v in VECTORS["telemetry"]} == {int(e) for e in Event}
    args = {v["arg"] for v in VECTORS["command"]}
    assert {-(2**31), 2**31 - 1} <= args
    telemetry = VECTORS["telemetry"]
    assert {-32768, 32767} <= {v["imu_deg"] for v in telemetry}
    assert any(v["imu_deg"] < 0 for v in telemetry) and any(v["delta_cm"] < 0 for v in telemetry)
    assert 255 in {v["battery"] for v in telemetry}
    distances = {v[side] for v in telemetry for side in ("left", "right", "front", "back")}
    assert {0, 255} <= distances


@pytest.mark.parametrize("vector", VECTORS["command"], ids=lambda v: v["name"])
def test_command_vector_both_ways(vector):
    data = bytes.fromhex(vector["hex"])
    command = Command(Action(vector["action"]), vector["arg"])
    assert Action(vector["action"]).name == vector["action_name"]
    assert command.to_bytes() == data
    assert Command.from_bytes(data) == command
    assert data[0] == 0xAA and data[1] == vector["action"]
    assert int.from_bytes(data[2:], "little", signed=True) == vector["arg"]


def test_the_checked_forms_cover_every_action_and_the_odometer_wrap():
    assert {v["action"] for v in VECTORS["checked_command"]} == {int(a) for a in Action}
    odometers = {v["odometer_cm"] for v in VECTORS["checked_telemetry"]}
    assert {0, 127, 128, 255} <= odometers
    crcs = {bytes.fromhex(v["hex"])[6] for v in VECTORS["checked_command"]}
    assert 0xAC in crcs  # a CRC byte that looks like a header must not restart the frame


@pytest.mark.parametrize("vector", VECTORS["checked_command"], ids=lambda v: v["name"])
def test_checked_command_vector_both_ways(vector):
    data = bytes.fromhex(vector["hex"])
    command = Command(Action(vector["action"]), vector["arg"])
    assert Action(vector["action"]).name == vector["action_name"]
    assert command.to_bytes(Form.CHECKED) == data
    assert Command.from_bytes(data) == command
    assert len(data) == 7 and data[0] == 0xAC and data[1] == vector["action"]
    assert int.from_bytes(data[2:6], "little", signed=True) == vector["arg"]
    assert crc_by_long_division(data[:6]) == data[6]
    decoder = wire.Decoder(Command)
    assert decoder.feed(data) == [command] and decoder.last_form is Form.CHECKED


@pytest.mark.parametrize("vector", VECTORS["checked_telemetry"], ids=lambda v: v["name"])
def test_checked_telemetry_vector_both_ways(vector):
    data = bytes.fromhex(vector["hex"])
    packet = CheckedTelemetry(*(vector[name] for name in CHECKED_FIELDS))
    assert Event(vector["event"]).name == vector["event_name"]
    assert packet.to_bytes() == data
    assert CheckedTelemetry.from_bytes(data) == packet
    assert data[0] == 0xBC and data[9] == vector["odometer_cm"]
    assert crc_by_long_division(data[:11]) == data[11]
    decoder = wire.Decoder(Telemetry)
    assert decoder.feed(data) == [packet] and decoder.last_form is Form.CHECKED


def test_the_odometer_difference_is_the_signed_distance_across_the_wrap():
    assert odometer_step(0, 9) == 9 and odometer_step(9, 0) == -9
    assert odometer_step(250, 3) == 9 and odometer_step(3, 250) == -9
    assert odometer_step(0, 127) == 127 and odometer_step(0, 128) == -128
    for previous in range(256):
        for moved in range(-128, 128):
            assert odometer_step(previous, (previous + moved) % 256) == moved


@pytest.mark.parametrize("vector", VECTORS["telemetry"], ids=lambda v: v["name"])
def test_telemetry_vector_both_ways(vector):
    data = bytes.fromhex(vector["hex"])
    packet = Telemetry(*(vector[name] for name in TELEMETRY_FIELDS))
    assert Event(vector["event"]).name == vector["event_name"]
    assert packet.to_bytes() == data
    assert Telemetry.from_bytes(data) == packet
    assert crc_by_long_division(data[:11]) == data[11]
    assert int.from_bytes(data[5:7], "little", signed=True) == vector["imu_deg"]
    assert int.from_bytes(data[9:10], "little", signed=True) == vector["delta_cm"]


@pytest.mark.parametrize("vector", VECTORS["invalid"], ids=lambda v: v["name"])
def test_invalid_vector_is_rejected_with_its_error(vector):
    with pytest.raises(getattr(wire, vector["error"])):
        KINDS[vector["packet"]].from_bytes(bytes.fromhex(vector["hex"]))


@pytest.mark.parametrize("vector", VECTORS["invalid"], ids=lambda v: v["name"])
def test_invalid_vector_is_dropped_by_the_decoder(vector):
    decoder = wire.Decoder(DECODERS[vector["packet"]])
    packets = decoder.feed(bytes.fromhex(vector["hex"]))
    assert len(packets) == (1 if vector.get("decoder_accepts") else 0)
