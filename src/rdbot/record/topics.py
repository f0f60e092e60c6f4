"""What a recording holds: its topics, their schemas, and the identity of the robot that made it.

One `Channels` per recording context: Foxglove's typed channels for the picture, JSON channels
(with their JSON Schemas) for the wire, the brain's ticks and its status. The recording's
metadata `rdbot` names the site and the wire it was made with (`identity`), so a replay can
refuse a recording of another site or protocol.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import foxglove
from foxglove import channels as fc

from rdbot import __version__
from rdbot.protocol.packets import COMMAND_SIZE, TELEMETRY_SIZE, Action, Event
from rdbot.sites import Site

WIRE_TELEMETRY = "/wire/telemetry"  # base → brain, the bytes as the brain read them
WIRE_COMMAND = "/wire/command"  # brain → base, the bytes as the brain wrote them
TICK = "/brain/tick"  # one per brain tick: its clock and inputs, for replay
STATUS = "/brain/status"
QUEUE = "/brain/queue"
POSE = "/brain/pose"
ESTIMATE = "/brain/estimate"
PATH = "/brain/path"
RANGES = "/brain/ranges"
SIGHTINGS = "/brain/sightings"  # markers the camera saw
TF = "/tf"
LOG = "/rosout"  # Foxglove's Log panel looks here first
WALLS = "/map/walls"
INFLATED = "/map/inflated"
MARKERS = "/map/markers"
SIM_TRUTH = "/sim/truth"
SIM_POSE = "/sim/pose"
SIM_STATUS = "/sim/status"
CAMERA_IMAGE = "/camera/image"  # when the vision path runs on pictures: the frames (JPEG)
CAMERA_ANNOTATIONS = "/camera/annotations"  # and the outlines of the markers found in them

METADATA = "rdbot"
SIM_METADATA = "sim"  # a simulated run's seed, people and trolleys

_BYTES = {"type": "string", "contentEncoding": "base64"}
_NUMBER_OR_NULL = {"type": ["number", "null"]}
WIRE_SCHEMA: dict[str, Any] = {
    "title": "rdbot.Wire", "type": "object", "required": ["data"],
    "properties": {"data": _BYTES}, "additionalProperties": False,
}
TICK_SCHEMA: dict[str, Any] = {
    "title": "rdbot.Tick", "type": "object",
    "required": ["now", "telemetry_bytes", "command_bytes", "detections", "requests", "codes"],
    "properties": {
        "now": {"type": "number", "description": "the brain's clock, seconds"},
        "telemetry_bytes": {"type": "integer", "minimum": 0},
        "command_bytes": {"type": "integer", "minimum": 0},
        "detections": {"type": "array", "items": {
            "type": "object", "required": ["id"],
            "properties": {"id": {"type": "integer"}, "range_m": _NUMBER_OR_NULL,
                           "bearing": _NUMBER_OR_NULL, "yaw": _NUMBER_OR_NULL}}},
        "requests": {"type": "array", "items": {
            "type": "object", "required": ["action", "role", "name"],
            "properties": {"action": {"type": "string"}, "role": {"type": "string"},
                           "name": {"type": "string"}, "room": {"type": ["string", "null"]},
                           "fields": {"type": "object"}}}},
        "codes": {"type": "array", "items": {"type": "string"},
                  "description": "delivery codes the brain drew this tick, in order"},
    },
    "additionalProperties": False,
}
STATUS_SCHEMA: dict[str, Any] = {
    "title": "rdbot.Status", "type": "object", "required": ["state"],
    "properties": {"state": {"type": "string"}, "x": {"type": "number"}, "y": {"type": "number"},
                   "angle": {"type": "number"}, "uncertainty_m": {"type": "number"},
                   "battery": {"type": ["integer", "null"]}},
}
QUEUE_SCHEMA: dict[str, Any] = {
    "title": "rdbot.Queue", "type": "object", "required": ["order", "queue"],
    "properties": {"order": {"type": ["object", "null"]}, "queue": {"type": "array"}},
}
SIM_SCHEMA: dict[str, Any] = {
    "title": "rdbot.SimTruth", "type": "object",
    "required": ["x", "y", "theta", "speed_mps", "battery_pct", "min_clearance_m", "nearest_person_m",
                 "collisions", "distance_m"],
    "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "theta": {"type": "number"},
        "speed_mps": {"type": "number"}, "battery_pct": {"type": "number"},
        "min_clearance_m": _NUMBER_OR_NULL, "nearest_person_m": _NUMBER_OR_NULL,
        "collisions": {"type": "array", "items": {"type": "object"}},
        "distance_m": {"type": "number"},
        "people": {"type": "array", "items": {"type": "array", "items": {"type": "number"},
                                              "minItems": 2, "maxItems": 2}},
    },
}
JSON_SCHEMAS = {WIRE_TELEMETRY: WIRE_SCHEMA, WIRE_COMMAND: WIRE_SCHEMA, TICK: TICK_SCHEMA,
                STATUS: STATUS_SCHEMA, QUEUE: QUEUE_SCHEMA, SIM_STATUS: SIM_SCHEMA}


class Channels:
    """Every channel of a recording, bound to one Foxglove context (its MCAP files and live server)."""

    def __init__(self, context: foxglove.Context, *, simulation: bool, camera: bool = False) -> None:
        def json_channel(topic: str) -> foxglove.Channel:
            return foxglove.Channel(topic, schema=JSON_SCHEMAS[topic], context=context)

        self.wire_telemetry = json_channel(WIRE_TELEMETRY)
        self.wire_command = json_channel(WIRE_COMMAND)
        self.tick = json_channel(TICK)
        self.status = json_channel(STATUS)
        self.queue = json_channel(QUEUE)
        self.pose = fc.PoseInFrameChannel(POSE, context=context)
        self.estimate = fc.SceneUpdateChannel(ESTIMATE, context=context)
        self.path = fc.PosesInFrameChannel(PATH, context=context)
        self.ranges = fc.LaserScanChannel(RANGES, context=context)
        self.sightings = fc.SceneUpdateChannel(SIGHTINGS, context=context)
        self.tf = fc.FrameTransformsChannel(TF, context=context)
        self.log = fc.LogChannel(LOG, context=context)
        self.walls = fc.GridChannel(WALLS, context=context)
        self.inflated = fc.GridChannel(INFLATED, context=context)
        self.markers = fc.SceneUpdateChannel(MARKERS, context=context)
        self.simulation = simulation
        if simulation:
            self.sim_truth = fc.SceneUpdateChannel(SIM_TRUTH, context=context)
            self.sim_pose = fc.PoseInFrameChannel(SIM_POSE, context=context)
            self.sim_status = json_channel(SIM_STATUS)
        self._context = context
        self.camera = False
        if camera:
            self.add_camera()

    def add_camera(self) -> None:
        """The camera's channels, if not there yet (a brain's, when the first frame is posted to it)."""
        if not self.camera:
            self.camera = True
            self.camera_image = fc.CompressedImageChannel(CAMERA_IMAGE, context=self._context)
            self.camera_annotations = fc.ImageAnnotationsChannel(CAMERA_ANNOTATIONS, context=self._context)


def topics(simulation: bool, camera: bool = False) -> tuple[str, ...]:
    """Every topic a recording of a simulated (or a real) robot holds (`camera`: its vision on pictures)."""
    real = (WIRE_TELEMETRY, WIRE_COMMAND, TICK, STATUS, QUEUE, POSE, ESTIMATE, PATH, RANGES, SIGHTINGS, TF,
            LOG, WALLS, INFLATED, MARKERS)
    return (real + ((SIM_TRUTH, SIM_POSE, SIM_STATUS) if simulation else ())
            + ((CAMERA_IMAGE, CAMERA_ANNOTATIONS) if camera else ()))


def protocol_id() -> str:
    """A fingerprint of the wire: packet sizes, actions and events (another wire, another fingerprint)."""
    spec = {"telemetry": TELEMETRY_SIZE, "command": COMMAND_SIZE,
            "actions": {a.name: int(a) for a in Action}, "events": {e.name: int(e) for e in Event}}
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def site_id(site: Site) -> str:
    """A fingerprint of a site's plan and marker registry."""
    digest = hashlib.sha256(site.walls().tobytes())
    for m in sorted(site.markers.values(), key=lambda m: m.id):
        digest.update(f"{m.id}:{m.x:.4f}:{m.y:.4f}:{m.facing:.4f};".encode())
    return digest.hexdigest()[:16]


def identity(site: Site, *, simulation: bool, clock: str) -> dict[str, str]:
    """The recording's `rdbot` metadata: who made it, on which site and wire, with which clock."""
    return {"rdbot": __version__, "site": site.name, "site_id": site_id(site), "protocol": protocol_id(),
            "simulation": str(simulation).lower(), "clock": clock}
