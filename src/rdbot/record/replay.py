"""Replay: a fresh brain fed a recording's clock, telemetry, detections and requests, tick by tick.

    result = replay(read(path), site)
    result.divergence is None      # "identical": every tick's commands are the recorded ones

The brain starts as the recorded one did (the `start` metadata: its pose, and the mission with
no order open) and draws the delivery codes the recorded one drew, so the only thing that can
tell the two apart is a change in the brain itself (its code or its site's settings). A
recording of another site or wire is refused (`ReplayError`). `extract` cuts a piece of a
recording to keep as a test case.
"""

from __future__ import annotations

import base64
import json
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rdbot.brain.core import BrainCore, _mission_config
from rdbot.geometry import Detection, Pose
from rdbot.locate import SavedPose
from rdbot.mission import MissionMachine, MissionState, SavedMission
from rdbot.protocol import Command, Decoder
from rdbot.record import topics as t
from rdbot.record.reader import Recording
from rdbot.record.sinks import ROTATION
from rdbot.sites import Site
from rdbot.vocab import Actor, Request, Role


class ReplayError(ValueError):
    """The recording cannot be replayed on this brain (another site or wire, a mission under way)."""


@dataclass(frozen=True, slots=True)
class Divergence:
    """The first tick whose commands differ: when, what was recorded, what the brain sent, its state."""

    tick: int
    now: float  # the brain's clock
    at_s: float  # seconds into the recording
    expected: bytes
    got: bytes
    state: dict[str, Any]


@dataclass(frozen=True, slots=True)
class ReplayResult:
    """How a replay went."""

    ticks: int  # ticks compared
    command_bytes: int  # recorded command bytes compared
    brain_s: float  # the brain's time the replay covered
    cpu_s: float
    divergence: Divergence | None

    @property
    def identical(self) -> bool:
        """Every compared tick sent exactly the recorded commands."""
        return self.divergence is None


def check_identity(recording: Recording, site: Site) -> None:
    """Refuse a recording made on another site or wire, or one with no identity at all."""
    meta = recording.metadata.get(t.METADATA)
    if meta is None:
        raise ReplayError(f"{recording.path} has no `{t.METADATA}` metadata: not an R.D recording")
    if meta.get("site") != site.name:
        raise ReplayError(f"{recording.path} is a recording of site {meta.get('site')!r}, not {site.name!r}: "
                          "give its site with --site")
    if meta.get("site_id") != t.site_id(site):
        raise ReplayError(f"{recording.path} was made on another plan or marker registry of {site.name} "
                          f"(site id {meta.get('site_id')}, this one {t.site_id(site)})")
    file = recording.metadata.get(ROTATION, {}).get("file", "1")
    if file != "1":
        raise ReplayError(f"{recording.path} is file {file} of a rotating recording, which starts mid-run: "
                          "a replay starts from the brain's first file")
    if meta.get("protocol") != t.protocol_id():
        raise ReplayError(f"{recording.path} was made with another version of the wire (protocol "
                          f"{meta.get('protocol')}, this brain speaks {t.protocol_id()})")


def fresh_brain(site: Site, start: dict[str, str], codes: Iterator[str]) -> BrainCore:
    """A brain started as the recorded one was, drawing the recorded codes."""
    if start.get("mission") != "fresh":
        raise ReplayError("the recording starts with a mission under way: a replay needs a brain that "
                          "starts with no order open (record from the brain's start)")
    config = _mission_config(site)
    spare = "0" * config.code_digits  # a diverged brain may draw more codes than were recorded

    mission = MissionMachine(site.room_markers, config, code_source=lambda: next(codes, spare))
    restored = SavedMission(
        state=MissionState(start["mission_state"]),
        known_ids=frozenset(i for i in start["known_ids"].split(",") if i),
        keypad_failures=int(start["keypad_failures"]), keypad_locked=start["keypad_locked"] == "true",
        returning_tray=start["returning_tray"] or None,
    )
    pose = json.loads(start["pose"])
    if start["localiser"] == "resumed":
        return BrainCore(site, mission=mission, restored=restored, last_pose=SavedPose.from_data(pose))
    start_pose = Pose(pose["x"], pose["y"], pose["theta"])
    return BrainCore(site, mission=mission, restored=restored, start=start_pose)


def _request(data: dict[str, Any]) -> Request:
    return Request(data["action"], Actor(Role(data["role"]), data["name"], data.get("room")), data["fields"])


def _detection(data: dict[str, Any]) -> Detection:
    return Detection(data["id"], data.get("range_m"), data.get("bearing"), data.get("yaw"))


def _stream(recording: Recording, topic: str) -> bytes:
    return b"".join(base64.b64decode(m["data"]) for _, m in recording.json(topic))


def offset_ns(recording: Recording) -> int:
    """Log time of "0 s into the recording": 0 on the simulated clock, else the first message's."""
    simulated = recording.metadata.get(t.METADATA, {}).get("clock") == "simulated"
    return 0 if simulated or not recording.entries else recording.entries[0].log_time


def replay(recording: Recording, site: Site) -> ReplayResult:
    """Replay `recording` on a fresh brain of `site`; ReplayError if it is not this robot's."""
    check_identity(recording, site)
    ticks = list(recording.json(t.TICK))
    codes = iter([code for _, tick in ticks for code in tick["codes"]])
    core = fresh_brain(site, recording.metadata.get("start", {}), codes)
    telemetry, commands = _stream(recording, t.WIRE_TELEMETRY), _stream(recording, t.WIRE_COMMAND)
    zero = offset_ns(recording)
    read_at = sent_at = compared = 0
    first = last = None
    cpu0 = time.process_time()
    for number, (log_time, tick) in enumerate(ticks):
        n, m = tick["telemetry_bytes"], tick["command_bytes"]
        if read_at + n > len(telemetry) or sent_at + m > len(commands):
            break  # the recording was cut here
        expected = commands[sent_at : sent_at + m]
        out = core.tick(tick["now"], telemetry[read_at : read_at + n],
                        [_detection(d) for d in tick["detections"]], [_request(r) for r in tick["requests"]])
        read_at, sent_at, compared = read_at + n, sent_at + m, number + 1
        first = tick["now"] if first is None else first
        last = tick["now"]
        if out.command != expected:
            divergence = Divergence(number, tick["now"], (log_time - zero) / 1e9, expected, out.command,
                                    _state(core))
            return ReplayResult(compared, sent_at, last - first, time.process_time() - cpu0, divergence)
    span = 0.0 if first is None or last is None else last - first
    return ReplayResult(compared, sent_at, span, time.process_time() - cpu0, None)


def _state(core: BrainCore) -> dict[str, Any]:
    snap = core.snapshot()
    keep = ("state", "x", "y", "angle", "destination", "pilot", "sensors", "uncertainty_m", "hatch")
    return {k: snap[k] for k in keep}


def commands_text(data: bytes) -> str:
    """Command bytes as a person reads them: "FWD 180, HEARTBEAT 0" (or "nothing")."""
    decoder: Decoder[Command] = Decoder(Command)
    packets = decoder.feed(data)
    text = ", ".join(f"{p.action.name} {p.arg}" for p in packets) or "nothing"
    return text + (f" (+{decoder.pending} bytes)" if decoder.pending else "")


def describe(result: ReplayResult) -> str:
    """The replay's verdict in one or two lines."""
    rate = f"{result.brain_s:.0f} s of brain time in {result.cpu_s:.2f} CPU s"
    if result.divergence is None:
        return f"identical: {result.ticks} ticks, {result.command_bytes} command bytes ({rate})"
    d = result.divergence
    s = d.state
    where = (f"state {s['state']}, pose ({s['x']:.2f}, {s['y']:.2f}, {s['angle']:.0f}°), "
             f"pilot {s['pilot']['phase']}/{s['pilot']['guard']}, destination {s['destination']}, "
             f"ranges {s['sensors']}")
    return (f"diverged at {d.at_s:.3f} s into the recording (brain clock {d.now:.3f} s, tick {d.tick}): "
            f"expected {commands_text(d.expected)}, got {commands_text(d.got)}\n  brain: {where}")


def extract(recording: Recording, t0: float, t1: float, out: Path) -> int:
    """Write the piece from `t0` to `t1` s into `recording` to `out`; the messages written.

    The brain's inputs (ticks and wire) are kept from the start up to `t1`, since a replay must
    rebuild the brain's state on its way to `t0`; everything else only between `t0` and `t1`.
    """
    from mcap.writer import Writer

    if not 0 <= t0 < t1:
        raise ValueError(f"the piece must run from T0 >= 0 to a later T1, got {t0:g} to {t1:g}")
    inputs = {t.TICK, t.WIRE_TELEMETRY, t.WIRE_COMMAND}
    zero = offset_ns(recording)
    lo, hi = zero + round(t0 * 1e9), zero + round(t1 * 1e9)
    with out.open("wb") as file:
        writer = Writer(file)
        writer.start(profile="", library="rdbot replay --extract")
        ids: dict[str, int] = {}
        for topic, info in recording.topics.items():
            schema_id = writer.register_schema(info.schema_name, info.schema_encoding, info.schema)
            ids[topic] = writer.register_channel(topic, info.encoding, schema_id)
        for name, values in recording.metadata.items():
            writer.add_metadata(name, values)
        piece = {"from_s": f"{t0:g}", "to_s": f"{t1:g}", "source": str(recording.path)}
        writer.add_metadata("extract", piece)
        written = 0
        for entry in recording.entries:
            if entry.log_time > hi or (entry.log_time < lo and entry.topic not in inputs):
                continue
            writer.add_message(ids[entry.topic], entry.log_time, entry.data, entry.log_time)
            written += 1
        writer.finish()
    return written
