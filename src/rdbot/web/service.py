"""The robot as the web sees it: the `RobotService` protocol a runner or shell implements for the app.

The web app (`rdbot.web.app.create_app`) never touches the brain, the store or the site directly:
it talks to one object that satisfies `RobotService`. The lock-step runner (simulation) and the
real-time shell (the robot) each provide one. Everything here is plain values; units are SI
(metres, radians, seconds) except where a key says otherwise (`angle` in degrees, as SPEC §5
asks of /status; sensor distances in cm as the base measures them).

The snapshot (`RobotService.snapshot()`) is one JSON-able mapping with these keys:

    state        MissionState name, e.g. "MISSION_IDLE"
    x, y         estimated position, metres in the map frame (SPEC §3)
    angle        estimated heading, degrees, clockwise from +x
    sensors      {"left", "right", "front", "back"}: cm, 0-255
    button       1 = tray on the payload button, 0 = none
    battery      percent 0-100, or None when unknown
    hatch        "locked" or "open"
    order        the current order {"id", "room", "status", ...} or None
    room         the current order's room or None
    eta_s        seconds until the current target is reached, or None
    queue        the waiting orders, oldest first: [{"id", "room", "status"}, ...]
    path         the planned path ahead: [[x, y], ...] in metres ([] when none)
    uncertainty_m  (optional) the position's uncertainty
    sim          simulation only: {"truth": {"x", "y", "angle"}, "people": [{"x", "y"}, ...]}

An order row (`orders()`, snapshot `order`, `queue`) holds at least "id", "room" and "status"
(rdbot.mission.OrderStatus: queued, active, loaded, delivered, cancelled, failed), may add who
and when ("created_by", "loaded_by", "created_at"...: wall-clock seconds since the epoch) and,
while the order is open, "code" (the app shows it only to staff and to the order's patient).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from rdbot.geometry import Detection
from rdbot.vocab import Message, Request


@dataclass(frozen=True, slots=True)
class SubmitResult:
    """The brain's answer to a request: accepted or refused with a reason a person can act on.

    `data` carries what the caller needs next, e.g. {"order": {...}} for an accepted order.
    An accepted order has been persisted before the result says `ok`.
    """

    ok: bool
    error: str | None = None
    data: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class MarkerInfo:
    """An ArUco marker of the site: id, position (m), the direction it faces (rad), and its label."""

    id: int
    x: float
    y: float
    theta: float
    label: str


@dataclass(frozen=True, slots=True)
class RoomInfo:
    """A patient room: its name (e.g. "F-024") and the marker at its door."""

    name: str
    marker_id: int


@dataclass(frozen=True, slots=True, eq=False)
class SiteMap:
    """What the dashboard draws: the wall raster and its scale, markers, rooms, the kitchen (and the
    markers' printed size, which the camera needs).

    `walls` is a 2-D boolean array, True = wall, row 0 at the top of the plan (map.bin's layout).
    """

    name: str
    meters_per_pixel: float
    walls: np.ndarray
    markers: Sequence[MarkerInfo]
    rooms: Sequence[RoomInfo]
    kitchen_marker: int
    marker_side_m: float = 0.15  # the printed black square's side, for the camera's range

    @property
    def width_m(self) -> float:
        """The plan's width in metres."""
        return self.walls.shape[1] * self.meters_per_pixel

    @property
    def height_m(self) -> float:
        """The plan's height in metres."""
        return self.walls.shape[0] * self.meters_per_pixel

    def room_names(self) -> tuple[str, ...]:
        """The names of the patient rooms, in the site's order."""
        return tuple(room.name for room in self.rooms)


Listener = Callable[[Message], None]
FrameWatcher = Callable[[bytes, str, Sequence[Any]], None]
"""(the frame's bytes as received, its format "JPEG" or "PNG", the sightings `detect` found in it)."""


class RobotService(Protocol):
    """The running robot (simulated or real) as the web app uses it.

    Threading: every method is called on the event loop that serves the app; listeners given to
    `subscribe` may be called from that loop or from another thread (the app copes with both).
    """

    @property
    def simulation(self) -> bool:
        """True when the robot, the hospital and its people are simulated (enables the virtual keypad)."""
        ...

    @property
    def site_map(self) -> SiteMap:
        """The site the robot runs on, for the floor plan and its metadata."""
        ...

    def snapshot(self) -> Mapping[str, Any]:
        """The robot's whole state now, with the keys listed in this module's docstring."""
        ...

    async def submit(self, request: Request) -> SubmitResult:
        """Hand a staff or patient action to the brain; an accepted order is persisted before `ok`."""
        ...

    async def detection(self, detection: Detection) -> SubmitResult:
        """A marker seen by the phone camera (GET /aruco); unknown ids are refused with a reason."""
        ...

    def frame(self, picture: bytes, kind: str, sightings: Sequence[Any]) -> None:
        """A camera frame POST /camera/frame received (its bytes as sent, "JPEG" or "PNG") and every
        marker `rdbot.vision.detect` found in it (`Sighting`s), after they were applied: for whoever
        watches the camera (a recorder). Nothing of the robot changes."""
        ...

    def orders(self, room: str | None = None) -> Sequence[Mapping[str, Any]]:
        """Every order, newest first, or only those of `room`."""
        ...

    def audit(self, limit: int) -> Sequence[Mapping[str, Any]]:
        """The newest `limit` rows of the audit trail: {"at", "event", "order_id", "actor", "detail"}."""
        ...

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Call `listener` with every brain → dashboard Message from now on; returns the unsubscriber.

        The service emits `robot_pos` ({"x", "y", "angle"} and, in simulation, "truth") at least
        5 times a second while the robot moves, tagged with the current order's room so that
        patient sees the robot approach, and state changes and alerts as they happen.
        """
        ...
