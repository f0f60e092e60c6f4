"""The recorder: taps a running brain at its seams and logs what it sensed, thought, sent - and the truth.

    recorder = Recorder.for_simulation(sim)        # log time = the simulated clock
    recorder.record_to(FileSink(Path("run.mcap")))  # and/or .serve("127.0.0.1", 8765) for Foxglove live
    ... run ...
    recorder.close()

It wraps the brain core's `tick` (the brain's clock, the telemetry bytes it read, detections,
requests in; the command bytes out: all a replay needs) and listens to the brain's dashboard
messages (mission states, alerts, navigation events) and the camera frames posted to it
(`rdbot.record.camera`). Nothing of the brain changes. If
recording fails (a full disk, anything), it stops, tells staff with an alert, and the robot
goes on.

What it takes at a seam is kept as plain values (the tick's bytes, the brain's snapshot, the
world's numbers) and turned into messages later, `batch` at a time, in the order taken: a
simulation runs the recorder's code in one warm loop every few hundred ticks instead of a little
of it cold at every tick, which costs it a third as much. A robot (`for_brain`) and a live viewer
(`serve`) get every message at once (`batch` 1). `close` writes what is still held.
"""

from __future__ import annotations

import base64
import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import foxglove

from rdbot.brain.core import BrainCore, BrainOutput
from rdbot.geometry import Detection
from rdbot.locate.localiser import LocaliserConfig
from rdbot.record import picture
from rdbot.record.camera import LENS_M, PostedTap
from rdbot.record.sinks import DiskFull, Sink
from rdbot.record.topics import METADATA, SIM_METADATA, Channels, identity
from rdbot.run.service import BrainService
from rdbot.sites import Site
from rdbot.vocab import Message, Request

Clock = Callable[[], int]  # log time, nanoseconds
_STATIC_S = 10.0  # how often the map is sent again while a live viewer may have joined
_CHECK_NS = 1_000_000_000  # how often (log time) the sinks check their size, age and the disk
SIM_PICTURE_S = 0.5  # a simulation's status channels: twice a simulated second (the cost of --record)
SIM_SCENE_S = 1.0  # and its 3D pictures once
SIM_IMAGE_S = 0.5  # and, when its camera renders frames, two pictures (~25 kB of JPEG each)
IMAGE_S = 0.5  # camera pictures (rendered, or posted to the brain) at most twice a second of log time
SIM_BATCH = 512  # messages a simulation's recorder holds before it writes them (a few simulated seconds)
Deferred = tuple[Callable[..., None], int, tuple[Any, ...]]  # (write, log time, its values)


def _stderr(text: str) -> None:
    print(f"rdbot record: {text}", file=sys.stderr, flush=True)


def tick_json(now: float, telemetry_bytes: int, command_bytes: int, detections: Sequence[Detection],
              requests: Sequence[Request], codes: Sequence[str]) -> bytes:
    """A /brain/tick message; the common tick, with only the clock and bytes, without json.dumps."""
    if detections or requests or codes:
        return json.dumps({"now": now, "telemetry_bytes": telemetry_bytes, "command_bytes": command_bytes,
                           "detections": [detection_data(d) for d in detections],
                           "requests": [request_data(r) for r in requests], "codes": list(codes)}).encode()
    return (f'{{"now":{now!r},"telemetry_bytes":{telemetry_bytes},"command_bytes":{command_bytes},'
            '"detections":[],"requests":[],"codes":[]}').encode()


def detection_data(d: Detection) -> dict[str, Any]:
    """A detection as the tick channel carries it."""
    return {"id": d.marker_id, "range_m": d.range_m, "bearing": d.bearing, "yaw": d.yaw}


def request_data(r: Request) -> dict[str, Any]:
    """A request as the tick channel carries it."""
    return {"action": r.action, "role": str(r.actor.role), "name": r.actor.name, "room": r.actor.room,
            "fields": dict(r.fields)}


def start_data(service: BrainService) -> dict[str, str]:
    """How the brain started (for a replay to start the same way): its pose, errors and mission."""
    snap = service.core.snapshot()
    saved = service.store.restore()
    position_m = float(snap["uncertainty"]["position_m"])
    fresh = math.isclose(position_m, LocaliserConfig().id_only_position_m)
    pose = service.store.restore_pose() if not fresh else None
    data = {"x": snap["x"], "y": snap["y"], "theta": math.radians(snap["angle"])}
    return {
        "localiser": "start" if pose is None else "resumed",
        "pose": json.dumps(pose.as_data() if pose is not None else data),
        "mission": "fresh" if saved.current is None and not saved.queue else "resumed",
        "mission_state": str(saved.state),
        "known_ids": ",".join(sorted(saved.known_ids)),
        "keypad_failures": str(saved.keypad_failures),
        "keypad_locked": str(saved.keypad_locked).lower(),
        "returning_tray": saved.returning_tray or "",
    }


class Recorder:
    """Logs one brain (and, in simulation, its world) to Foxglove sinks; see the module docstring."""

    def __init__(self, site: Site, *, simulation: bool, clock_ns: Clock, clock_name: str,
                 picture_s: float = 0.2, scene_s: float = 0.2, batch: int = 1, camera: bool = False,
                 image_s: float = IMAGE_S, log: Callable[[str], None] = _stderr) -> None:
        self.site = site
        self.context = foxglove.Context()
        self.ch = Channels(self.context, simulation=simulation, camera=camera)
        self._clock = clock_ns
        self._clock_name = clock_name
        self._picture_ns = round(picture_s * 1e9)  # the status channels (the plots' and the report's numbers)
        self._scene_ns = round(scene_s * 1e9)  # the 3D pictures (Foxglove's messages: dearer to build)
        self._batch = batch
        self._pending: list[Deferred] = []  # what was taken, in order, not yet written
        self._log = log
        self._sinks: list[Sink] = []
        self._server: foxglove.WebSocketServer | None = None
        self._service: BrainService | None = None
        self._truth: Callable[[int, bool], None] | None = None
        self._camera: Any = None  # a CameraTap, when the simulated vision path runs on pictures
        self._posted = PostedTap(self.ch, self.defer, image_s)  # the frames posted to the brain
        self.active = True
        self.failure: str | None = None
        self._next_picture: float = -math.inf
        self._next_scene: float = -math.inf
        self._next_static: float = -math.inf
        self._due: float = -math.inf  # the log time from which _on_tick has something to do
        self._statics_due = True
        self._path: list[Any] | None = None
        self._queue: Any = None
        self._state: str | None = None
        self._next_check = 0
        self.metadata: dict[str, dict[str, str]] = {}  # more metadata for every file

    @classmethod
    def for_simulation(cls, sim: Any, *, image_s: float = SIM_IMAGE_S, **kwargs: Any) -> Recorder:
        """A recorder of a lock-step `Simulation` (rdbot.run.lockstep), its clock the simulated one.

        A simulation runs many times faster than real time, so unless told otherwise its status
        channels come twice a simulated second (`picture_s`), its 3D pictures once (`scene_s`), and
        its messages are written `SIM_BATCH` at a time. A simulation whose camera renders frames
        records them (`rdbot.record.camera`), one every `image_s` seconds at most.
        """
        from rdbot.record.camera import CameraTap
        from rdbot.record.truth import TruthTap

        kwargs.setdefault("picture_s", SIM_PICTURE_S)
        kwargs.setdefault("scene_s", SIM_SCENE_S)
        kwargs.setdefault("batch", SIM_BATCH)
        frames = hasattr(sim.world.camera, "last_frame")
        recorder = cls(sim.site, simulation=True, clock_ns=lambda: round(sim.now * 1e9),
                       clock_name="simulated", camera=frames, image_s=image_s, **kwargs)
        if frames:
            recorder._camera = CameraTap(sim.world.camera, recorder.ch, recorder.defer, image_s)
        recorder.attach(sim.service)
        tap = TruthTap(sim, recorder.ch, recorder.defer)
        recorder._truth = tap.log
        recorder.metadata[SIM_METADATA] = tap.metadata()
        return recorder

    @classmethod
    def for_brain(cls, site: Site, **kwargs: Any) -> Recorder:
        """A recorder of a real-time brain: log time is the wall clock."""
        return cls(site, simulation=False, clock_ns=time.time_ns, clock_name="wall", **kwargs)

    def camera_rate(self, hz: float) -> None:
        """Record at most `hz` camera pictures a second of log time (rendered, or posted to the brain)."""
        self._posted.image_ns = round(1e9 / hz)
        if self._camera is not None:
            self._camera.image_ns = round(1e9 / hz)

    # -- where it goes ---------------------------------------------------------------------------

    def record_to(self, sink: Sink) -> None:
        """Write the recording to `sink` (a file, or a rotating folder) from now on."""
        metadata = {METADATA: identity(self.site, simulation=self.ch.simulation, clock=self._clock_name),
                    **self.metadata}
        if self._service is not None:
            metadata["start"] = start_data(self._service)
        sink.open(self.context, metadata)
        self._sinks.append(sink)
        self._statics_due = True

    def serve(self, host: str, port: int) -> int:
        """Serve the same channels live to Foxglove on host:port (0: any free port); the bound port."""
        recorder = self

        class Joined(foxglove.ServerListener):  # a viewer that subscribes gets the map again
            def on_subscribe(self, client: Any, channel: Any) -> None:
                recorder._statics_due = True

        self._server = foxglove.start_server(name=f"R.D {self.site.name}", host=host, port=port,
                                             context=self.context, server_listener=Joined())
        self._batch = 1  # a viewer sees each message as it happens
        return int(self._server.port)

    # -- the seams -------------------------------------------------------------------------------

    def attach(self, service: BrainService) -> None:
        """Tap `service`'s core ticks, hear its messages and see its posted frames (before its first tick)."""
        self._service = service
        core = service.core
        inner = core.tick

        def tick(now: float, telemetry: bytes = b"", detections: Sequence[Detection] = (),
                 requests: Sequence[Request] = ()) -> BrainOutput:
            out = inner(now, telemetry, detections, requests)
            if self.active:
                try:
                    messages, ns = out.messages, self._clock()
                    codes = [str(m.data["code"]) for m in messages if m.action == "order_code"] \
                        if messages else ()
                    values = (now, bytes(telemetry), out.command, detections, requests, codes)
                    self._pending.append((self._write_tick, ns, values))
                    if ns >= self._due or self._statics_due:
                        self._on_tick(core, ns)
                    if len(self._pending) >= self._batch:
                        self._flush()
                except Exception as exc:  # recording must never stop the robot: stop recording instead
                    self.stop(f"recording stopped: {exc}")
            return out

        def hear(message: Message) -> None:
            if self.active:
                try:
                    self._on_message(message)
                except Exception as exc:
                    self.stop(f"recording stopped: {exc}")

        def see(picture: bytes, kind: str, sightings: Sequence[Any]) -> None:
            if self.active:
                try:
                    self._posted.take(self._clock(), picture, kind, sightings)
                except Exception as exc:
                    self.stop(f"recording stopped: {exc}")

        core.tick = tick  # type: ignore[method-assign]
        service.subscribe(hear)
        service.watch_frames(see)

    def defer(self, write: Callable[..., None], ns: int, *values: Any) -> None:
        """Have `write(ns, *values)` called when the batch is written (at once if `batch` is 1)."""
        self._pending.append((write, ns, values))
        if len(self._pending) >= self._batch:
            self._flush()

    def _flush(self) -> None:
        pending, self._pending = self._pending, []
        for write, ns, values in pending:
            write(ns, *values)

    def stop(self, why: str) -> None:
        """Stop recording (the brain goes on), telling staff why with an alert."""
        if not self.active:
            return
        self.active = False
        self.failure = why
        self._pending.clear()  # what failed to be written is not tried again
        self._log(why)
        self.close()
        if self._service is not None:
            alert = Message("alert", {"msg": why, "kind": "recorder", "order_id": None}, staff_only=True)
            for listener in self._service.listeners:
                listener(alert)

    def close(self) -> None:
        """Write what is held, finish every file and stop the live server."""
        if self.active and self._pending:
            try:
                self._flush()
            except Exception as exc:
                self.stop(f"recording stopped: {exc}")  # which closes again, with nothing held
                return
        for sink in self._sinks:
            sink.close()
        self._sinks.clear()
        if self._server is not None:
            self._server.stop()
            self._server = None

    # -- what is logged --------------------------------------------------------------------------

    def _on_tick(self, core: BrainCore, ns: int) -> None:
        """What is due besides the tick itself: the disk checks, the map, the pictures."""
        if self._statics_due or ns >= self._next_check:
            self._housekeeping(ns)
        if ns >= self._next_picture:
            self._next_picture = ns + self._picture_ns
            scene = ns >= self._next_scene
            if scene:
                self._next_scene = ns + self._scene_ns
            self._picture(ns, core.snapshot(), scene)
            if self._truth is not None:
                self._truth(ns, scene)
        camera = self._camera
        if camera is not None and ns >= camera.next_ns:
            camera.poll(ns)
        self._due = min(self._next_picture, self._next_check, math.inf if camera is None else camera.next_ns)

    def _write_tick(self, ns: int, now: float, telemetry: bytes, command: bytes,
                    detections: Sequence[Detection], requests: Sequence[Request],
                    codes: Sequence[str]) -> None:
        ch = self.ch
        if telemetry:  # the SDK's channel under Channel.log: these are bytes already
            ch.wire_telemetry.base.log(b'{"data":"' + base64.b64encode(telemetry) + b'"}', ns, None)
        if command:
            ch.wire_command.base.log(b'{"data":"' + base64.b64encode(command) + b'"}', ns, None)
        ch.tick.base.log(tick_json(now, len(telemetry), len(command), detections, requests, codes), ns, None)
        if detections:
            ch.sightings.log(self._sightings(ns, detections), log_time=ns)

    def _housekeeping(self, ns: int) -> None:
        if ns >= self._next_check:
            self._next_check = ns + _CHECK_NS
            try:
                for sink in self._sinks:
                    self._statics_due |= sink.check()
            except DiskFull:
                self._flush()  # what was taken before the disk ran short still goes in (the reserve)
                raise
            if self._server is not None and ns >= self._next_static:
                self._next_static = ns + round(_STATIC_S * 1e9)
                self._statics_due = True
        if self._statics_due:
            self._statics_due = False
            self.defer(self._write_statics, ns)
            self._path = None  # the next picture sends the path again
            self._queue = None

    def _write_statics(self, ns: int) -> None:
        site, ch = self.site, self.ch
        grid = site.grid()
        ch.walls.log(picture.grid(ns, grid.walls, grid.cell_size_m), log_time=ns)
        ch.inflated.log(picture.grid(ns, grid.blocked, grid.cell_size_m), log_time=ns)
        ch.markers.log(picture.markers(ns, self._registry()), log_time=ns)

    def _registry(self) -> list[tuple[int, float, float, float, str]]:
        return [(m.id, m.x, m.y, m.facing, m.label or "") for m in self.site.markers.values()]

    def _sightings(self, ns: int, detections: Sequence[Detection]) -> Any:
        seen = {d.marker_id for d in detections}
        registry = [m for m in self._registry() if m[0] in seen]
        return picture.markers(ns, registry, seen)

    def _picture(self, ns: int, snap: Mapping[str, Any], scene: bool) -> None:
        """Take the brain's picture: what changed of the path and the queue is told now."""
        path = snap["path"]
        if path != self._path:
            self._path = path
            self.defer(self._write_path, ns, path)
        queue = {"order": snap["order"], "queue": snap["queue"]}
        if queue != self._queue:
            self._queue = queue
            self.defer(self._write_queue, ns, queue)
        self.defer(self._write_picture, ns, snap, scene)

    def _write_picture(self, ns: int, snap: Mapping[str, Any], scene: bool) -> None:
        ch = self.ch
        x, y, theta = float(snap["x"]), float(snap["y"]), math.radians(float(snap["angle"]))
        if scene:
            lens = LENS_M if self.ch.camera else None
            ch.tf.log(picture.transform(ns, x, y, theta, lens), log_time=ns)
            ch.pose.log(picture.pose_in_frame(ns, x, y, theta), log_time=ns)
            ch.estimate.log(picture.estimate(ns, snap), log_time=ns)
            ch.ranges.log(picture.ranges(ns, snap["sensors"]), log_time=ns)
        order = snap["order"]
        ch.status.log({
            "state": snap["state"], "x": x, "y": y, "angle": snap["angle"],
            "uncertainty_m": snap["uncertainty_m"],
            "battery": snap["battery"], "hatch": snap["hatch"], "destination": snap["destination"],
            "order_id": order["id"] if order else None, "eta_s": snap["eta_s"], "pilot": snap["pilot"],
            "sensors": snap["sensors"], "telemetry_ok": snap["telemetry"]["ok"],
        }, log_time=ns)

    def _write_path(self, ns: int, path: Sequence[Sequence[float]]) -> None:
        self.ch.path.log(picture.path(ns, path), log_time=ns)

    def _write_queue(self, ns: int, queue: dict[str, Any]) -> None:
        self.ch.queue.log(queue, log_time=ns)

    def _on_message(self, message: Message) -> None:
        ns, data = self._clock(), message.data
        line = _log_line(message, self._state)
        if message.action == "robot_status":
            self._state = str(data.get("state"))
        if line is not None:
            self.defer(self._write_log, ns, *line)

    def _write_log(self, ns: int, level: str, name: str, text: str) -> None:
        self.ch.log.log(picture.log(ns, level, name, text), log_time=ns)


def _log_line(message: Message, state: str | None) -> tuple[str, str, str] | None:
    """(level, name, text) of a dashboard message worth a log line (codes are never written)."""
    data = message.data
    if message.action == "alert":
        return "warning", "alert", str(data.get("msg"))
    if message.action == "error":
        return "warning", "refused", str(data.get("msg"))
    if message.action == "nav_event":
        return "info", f"nav.{data.get('kind')}", str(data.get("msg"))
    if message.action == "robot_status" and data.get("state") != state:
        return "info", "mission", f"state {data.get('state')} (order {data.get('order_id')})"
    if message.action == "recalibration":
        return "info", "locate", ", ".join(f"{k} {v}" for k, v in data.items())
    if message.action == "status_update":
        order = data.get("order") or {}
        return "info", "order", f"order {order.get('id')} {order.get('status')}"
    return None
