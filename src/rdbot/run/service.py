"""BrainService: the shell around a BrainCore - persists, writes to the base, fans out to dashboards.

Both runners drive one: the lock-step simulation (virtual clock) and the real-time brain (the
serial port). It implements the web app's `RobotService`, so the dashboard talks to the same
object whether the robot is simulated or real. Each tick's output is carried out in this order:
commands go to the base first (a STOP must never wait for a disk), then the records are
committed to the store, then messages go to the dashboards - an accepted order is on disk before
anyone hears of it. A crash between the first two steps leaves the store one step behind the
base, which the brain's restart handles (it re-sends what the stored state needs).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from rdbot.brain.core import BrainCore, BrainOutput
from rdbot.geometry import Detection
from rdbot.protocol import Link
from rdbot.sites import Site
from rdbot.store import Store
from rdbot.vocab import Message, Request
from rdbot.web.service import FrameWatcher, Listener, MarkerInfo, RoomInfo, SiteMap, SubmitResult


def site_map(site: Site) -> SiteMap:
    """What the dashboard draws of `site`."""
    return SiteMap(
        name=site.name,
        meters_per_pixel=site.meters_per_pixel,
        walls=site.walls(),
        markers=tuple(MarkerInfo(m.id, m.x, m.y, m.facing, m.label) for m in site.markers.values()),
        rooms=tuple(RoomInfo(r.name, r.marker_id) for r in site.rooms.values()),
        kitchen_marker=site.kitchen_marker,
        marker_side_m=site.marker_side_m,
    )


class BrainService:
    """One BrainCore with its store, its link to the base and its dashboard listeners.

    `clock` gives the brain's time (virtual or monotonic seconds); `extras` adds keys to the
    snapshot (the simulation's ground truth and people under "sim").
    """

    def __init__(
        self,
        site: Site,
        core: BrainCore,
        store: Store,
        link: Link,
        clock: Callable[[], float],
        *,
        simulation: bool,
        extras: Callable[[], Mapping[str, Any]] | None = None,
    ) -> None:
        self._site = site
        self._site_map: SiteMap | None = None
        self.core = core
        self.store = store
        self._link = link
        self._clock = clock
        self._simulation = simulation
        self._extras = extras
        self._listeners: list[Listener] = []
        self._frame_watchers: list[FrameWatcher] = []
        self.messages_sent = 0

    # -- driving the core ------------------------------------------------------------------------

    def tick(
        self, telemetry: bytes = b"", detections: Sequence[Detection] = (), requests: Sequence[Request] = ()
    ) -> BrainOutput:
        """One brain tick at the clock's time with what has arrived; its effects are carried out."""
        out = self.core.tick(self._clock(), telemetry, detections, requests)
        if out.command:
            self._link.write(out.command)
        if out.records:
            self.store.apply(out.records)
        for message in out.messages:
            self._publish(message)
        return out

    def _publish(self, message: Message) -> None:
        self.messages_sent += 1
        for listener in tuple(self._listeners):
            listener(message)

    # -- RobotService ----------------------------------------------------------------------------

    @property
    def simulation(self) -> bool:
        """True when the robot and the hospital are simulated."""
        return self._simulation

    @property
    def site_map(self) -> SiteMap:
        """The site's plan and registry, built once."""
        if self._site_map is None:
            self._site_map = site_map(self._site)
        return self._site_map

    def snapshot(self) -> Mapping[str, Any]:
        """The brain's snapshot, plus the simulation's ground truth when there is one."""
        snap = self.core.snapshot()
        if self._extras is not None:
            snap["sim"] = dict(self._extras())
        return snap

    async def submit(self, request: Request) -> SubmitResult:
        """Tick the brain with `request` at once; refused requests come back with the brain's reason."""
        return _result(self.tick(requests=(request,)))

    async def detection(self, detection: Detection) -> SubmitResult:
        """A phone-camera detection: known ids recalibrate, unknown ones are refused with a reason."""
        if detection.marker_id not in self._site.markers:
            known = ", ".join(str(i) for i in sorted(self._site.markers))
            return SubmitResult(
                False, f"marker {detection.marker_id} is not in site {self._site.name}'s registry ({known})"
            )
        return _result(self.tick(detections=(detection,)))

    def frame(self, picture: bytes, kind: str, sightings: Sequence[Any]) -> None:
        """A camera frame the app received and what `detect` found in it: told to the frame watchers."""
        for watcher in tuple(self._frame_watchers):
            watcher(picture, kind, sightings)

    def orders(self, room: str | None = None) -> Sequence[Mapping[str, Any]]:
        """Every stored order, newest first, or those of `room`."""
        rows = [
            {**s.order.as_row(), "created_at": s.created_at, "updated_at": s.updated_at}
            for s in self.store.orders(room)
        ]
        return sorted(rows, key=lambda row: row["created_at"], reverse=True)

    def audit(self, limit: int) -> Sequence[Mapping[str, Any]]:
        """The newest `limit` audit rows."""
        return [
            {
                "at": e.recorded_at, "event": e.event, "order_id": e.order_id, "actor": e.actor,
                "role": e.role, "detail": e.detail,
            }
            for e in self.store.audit(limit=limit)
        ]

    @property
    def listeners(self) -> tuple[Listener, ...]:
        """Who hears the messages (a restarted brain's service takes them over)."""
        return tuple(self._listeners)

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Hear every message from now on; call the result to stop."""
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener) if listener in self._listeners else None

    @property
    def frame_watchers(self) -> tuple[FrameWatcher, ...]:
        """Who is told of the camera's frames (a restarted brain's service takes them over)."""
        return tuple(self._frame_watchers)

    def watch_frames(self, watcher: FrameWatcher) -> Callable[[], None]:
        """Have `watcher` told of every camera frame (`frame`) from now on; call the result to stop."""
        self._frame_watchers.append(watcher)
        return lambda: self._frame_watchers.remove(watcher) if watcher in self._frame_watchers else None


def _result(out: BrainOutput) -> SubmitResult:
    if out.errors:
        return SubmitResult(False, "; ".join(out.errors))
    orders = [r.data for r in out.records if r.kind == "order"]
    return SubmitResult(True, None, {"order": _public(orders[-1])} if orders else {})


def _public(row: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k != "code"}
