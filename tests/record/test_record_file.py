"""A recorded scenario read back with the `mcap` reader: channels, schemas, counts, times, validity."""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import jsonschema
import pytest
from mcap.reader import make_reader
from record_proto import decoder

from rdbot.record import topics as t
from rdbot.record.reader import RecordingError, read
from rdbot.record.recorder import SIM_PICTURE_S, SIM_SCENE_S
from rdbot.sites import demo_site


def test_every_channel_is_present_with_its_schema(recorded):
    with recorded.path.open("rb") as file:
        summary = make_reader(file).get_summary()
    assert summary is not None
    declared = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    assert set(declared) == set(t.topics(simulation=True))
    for topic, schema in declared.items():
        assert schema.data, topic
        expected = "jsonschema" if topic in t.JSON_SCHEMAS else "protobuf"
        assert schema.encoding == expected, topic
    assert declared[t.TF].name == "foxglove.FrameTransforms"
    assert declared[t.WALLS].name == "foxglove.Grid"
    assert declared[t.RANGES].name == "foxglove.LaserScan"
    assert declared[t.ESTIMATE].name == "foxglove.SceneUpdate"
    assert declared[t.PATH].name == "foxglove.PosesInFrame"
    assert declared[t.LOG].name == "foxglove.Log"


def test_the_message_counts_match_the_run(recorded):
    rec, tally = read(recorded.path), recorded.tally
    ticks = [m for _, m in rec.json(t.TICK)]
    assert len(ticks) == tally.ticks
    telemetry = [base64.b64decode(m["data"]) for _, m in rec.json(t.WIRE_TELEMETRY)]
    assert sum(len(chunk) for chunk in telemetry) == tally.telemetry_bytes
    assert sum(m["telemetry_bytes"] for m in ticks) == tally.telemetry_bytes
    wire_commands = [base64.b64decode(m["data"]) for _, m in rec.json(t.WIRE_COMMAND)]
    assert wire_commands == [command for _, command in tally.commands]
    assert sum(len(m["requests"]) for m in ticks) == tally.requests
    heard = [message for _, message in recorded.sim.messages]
    alerts = sum(message.action == "alert" for message in heard)
    log = decoder(rec.topics[t.LOG].schema_name, rec.topics[t.LOG].schema)
    logged = [(m.name, m.message) for m in (log(e.data) for e in rec.entries if e.topic == t.LOG)]
    assert sum(name == "alert" for name, _ in logged) == alerts == recorded.summary["alerts"]
    states = [m.data["state"] for m in heard if m.action == "robot_status"]
    changes = sum(1 for before, after in zip([None, *states], states, strict=False) if before != after)
    assert sum(name == "mission" for name, _ in logged) == changes
    assert rec.count(t.WALLS) == rec.count(t.INFLATED) == rec.count(t.MARKERS) == 1
    sim_s = recorded.summary["sim_s"]  # a simulation's status twice a second, its 3D pictures once
    assert rec.count(t.STATUS) == rec.count(t.SIM_STATUS)
    assert sim_s / SIM_PICTURE_S - 1 <= rec.count(t.STATUS) <= sim_s / SIM_PICTURE_S + 2
    assert rec.count(t.TF) == rec.count(t.ESTIMATE) == rec.count(t.SIM_TRUTH) == rec.count(t.SIM_POSE)
    assert sim_s / SIM_SCENE_S - 1 <= rec.count(t.TF) <= sim_s / SIM_SCENE_S + 2


def test_log_times_never_go_back_and_follow_the_simulated_clock(recorded):
    rec = read(recorded.path)
    times = [entry.log_time for entry in rec.entries]
    assert all(a <= b for a, b in zip(times, times[1:], strict=False))
    for log_time, tick in rec.json(t.TICK):
        assert log_time == round(tick["now"] * 1e9)
    assert times[-1] / 1e9 == pytest.approx(recorded.sim.now, abs=0.1)


def test_the_metadata_names_the_site_and_the_wire(recorded):
    meta = read(recorded.path).metadata
    site = demo_site()
    assert meta[t.METADATA]["site"] == site.name
    assert meta[t.METADATA]["site_id"] == t.site_id(site)
    assert meta[t.METADATA]["protocol"] == t.protocol_id()
    assert meta[t.METADATA]["clock"] == "simulated"
    assert meta["start"]["localiser"] == "start" and meta["start"]["mission"] == "fresh"


def test_every_message_validates_against_its_schema(recorded):
    """Protobuf messages decode with the recording's own descriptors, re-encode to the same bytes and
    carry no unknown fields; JSON messages satisfy their channel's JSON Schema."""
    rec = read(recorded.path)
    checked: dict[str, int] = {}
    validators = {topic: jsonschema.Draft202012Validator(json.loads(info.schema))
                  for topic, info in rec.topics.items() if info.schema_encoding == "jsonschema"}
    for entry in rec.entries:
        info = rec.topics[entry.topic]
        if info.schema_encoding == "protobuf":
            message = decoder(info.schema_name, info.schema)(entry.data)
            assert message.SerializeToString() == entry.data, entry.topic
            message.DiscardUnknownFields()
            assert message.SerializeToString() == entry.data, f"{entry.topic}: fields its schema lacks"
            if hasattr(message, "frame_id"):
                assert message.frame_id in ("map", "base_link", "camera"), entry.topic
        else:
            validators[entry.topic].validate(json.loads(entry.data))
        checked[entry.topic] = checked.get(entry.topic, 0) + 1
    assert set(checked) == set(t.topics(simulation=True))


def test_the_estimate_and_the_truth_are_in_place_on_the_plan(recorded):
    rec = read(recorded.path)
    site = demo_site()
    pose = decoder("foxglove.PoseInFrame", rec.topics[t.SIM_POSE].schema)
    for entry in rec.entries[:: max(1, len(rec.entries) // 200)]:
        if entry.topic == t.SIM_POSE:
            p = pose(entry.data).pose.position
            assert 0 <= p.x <= site.width_m and 0 <= p.y <= site.height_m
    grid = decoder("foxglove.Grid", rec.topics[t.WALLS].schema)(
        next(e.data for e in rec.entries if e.topic == t.WALLS))
    rows = len(grid.data) // grid.row_stride
    assert (rows, grid.column_count) == site.grid().shape
    assert math.isclose(grid.cell_size.x, site.grid().cell_size_m)


@pytest.mark.parametrize("keep", [0.3, 0.7, 0.999])
def test_a_cut_recording_reads_up_to_the_damage_with_one_line(recorded, tmp_path: Path, keep: float):
    whole = read(recorded.path)
    data = recorded.path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * keep)])
    rec = read(cut)
    assert rec.damage is not None and "\n" not in rec.damage and str(cut) in rec.damage
    assert 0 < len(rec.entries) <= len(whole.entries)
    assert rec.entries == whole.entries[: len(rec.entries)]
    assert rec.metadata == whole.metadata


def test_a_corrupt_chunk_reads_up_to_the_damage(recorded, tmp_path: Path):
    with recorded.path.open("rb") as file:
        chunks = make_reader(file).get_summary().chunk_indexes
    assert len(chunks) >= 3
    second = chunks[1]
    middle = second.chunk_start_offset + second.chunk_length // 2
    data = bytearray(recorded.path.read_bytes())
    data[middle : middle + 64] = bytes(64)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    rec = read(bad)
    assert rec.damage is not None and "\n" not in rec.damage
    assert 0 < len(rec.entries) < len(read(recorded.path).entries)


def test_a_file_that_is_no_recording_is_refused_by_name(tmp_path: Path):
    other = tmp_path / "notes.mcap"
    other.write_text("hello")
    with pytest.raises(RecordingError, match="not an MCAP recording"):
        read(other)
    with pytest.raises(RecordingError, match="cannot read"):
        read(tmp_path / "missing.mcap")
