"""Plain-value helpers for brain tests: a small corridor site and a kinematic stand-in for the base.

`KinematicBase` obeys command bytes the way SPEC §2 describes them (FWD/BACK at a fixed speed,
LEFT/RIGHT by the angle argument, STOP, the front-obstacle stop with its event sent 3 times,
delivery mode: OPEN_SERVO then the tray taken -> event 2) and reports telemetry bytes. It is
exact and noiseless, so brain tests can assert on positions.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rdbot.geometry import Detection, Pose, wrap_angle
from rdbot.nav.grid import CoarseGrid
from rdbot.protocol import Action, Command, Decoder, Event, Telemetry
from rdbot.sites.model import Marker, Room, Site, calibrated_pose

MPP = 0.05  # metres per pixel of the test floor
WIDTH_M, HEIGHT_M = 12.0, 3.0


def _marker(marker_id: int, x: float, y: float, facing: float, label: str) -> Marker:
    return Marker(marker_id, x, y, facing, label, calibrated_pose(x, y, facing, 1.0))


def corridor_site(*, wall: bool = False, island: bool = False, brain: dict | None = None) -> Site:
    """A 12 m x 3 m corridor: kitchen marker 29 on the left end, room F-024's marker 24 on the right.

    `wall`: a partition from the top wall down to y = 1.8 m at x = 6 m, so paths must go round it.
    `island`: a block from x = 4 to 8 m, y = 1.2 to 1.8 m: two lanes, above and below it.
    """
    rows, cols = round(HEIGHT_M / MPP), round(WIDTH_M / MPP)
    walls = np.zeros((rows, cols), dtype=bool)
    walls[0, :] = walls[-1, :] = walls[:, 0] = walls[:, -1] = True
    if wall:
        walls[: round(1.8 / MPP), round(5.9 / MPP) : round(6.1 / MPP)] = True
    if island:
        walls[round(1.2 / MPP) : round(1.8 / MPP), round(4.0 / MPP) : round(8.0 / MPP)] = True
    markers = {
        29: _marker(29, MPP, 1.5, 0.0, "Kitchen"),
        24: _marker(24, WIDTH_M - MPP, 1.5, math.pi, "Room F-024"),
        201: _marker(201, 3.0, MPP, math.pi / 2, "Corridor"),
    }
    site = Site(
        name="corridor",
        source=Path("corridor.toml"),
        map_path=Path("corridor.bin"),
        meters_per_pixel=MPP,
        cell_size_m=0.2,
        robot_radius_m=0.2,
        reading_distance_m=1.0,
        markers=markers,
        rooms={"F-024": Room("F-024", 24, "0024")},
        kitchen_marker=29,
        home_markers=frozenset({29, 0}),
        wall_raster=walls,
        coarse_grid=CoarseGrid.from_walls(walls, MPP, 0.2, 0.2),
        brain_settings=brain or {},
    )
    return site


Ranges = tuple[int, int, int, int]  # left, right, front, back, cm


def open_floor(pose: Pose) -> Ranges:
    """Nothing near on any side."""
    return 100, 100, 200, 200


@dataclass
class KinematicBase:
    """The base and its robot reduced to exact kinematics; see the module docstring."""

    pose: Pose
    ranges: Callable[[Pose], Ranges] = open_floor
    speed: float = 0.4  # m/s at cruise
    turn_rate: float = math.radians(120)  # rad/s when pivoting
    button: int = 1
    battery: int = 90
    held: bool = False  # pressed against something: the wheels turn (odometry counts), the body stays
    received: list[Command] = field(default_factory=list)
    _motion: str = "stop"  # "fwd", "back", "pivot", "spin", "stop"
    _pivot_left: float = 0.0  # signed radians still to turn
    _yaw: float = 0.0  # integrated, radians, positive clockwise
    _carry_cm: float = 0.0
    _events: list[Event] = field(default_factory=list)
    _hatch_open: bool = False

    def obey(self, data: bytes) -> None:
        """Act on zero or more whole commands, of either form."""
        for command in Decoder(Command).feed(data):
            self.received.append(command)
            action, arg = command.action, command.arg
            if action is Action.FWD:
                self._motion = "fwd"
            elif action is Action.BACK:
                self._motion = "back"
            elif action in (Action.LEFT, Action.RIGHT):
                sign = 1.0 if action is Action.RIGHT else -1.0
                self._motion = "pivot" if arg else "spin"
                self._pivot_left = sign * math.radians(arg if arg else 360.0)
            elif action is Action.STOP:
                self._motion = "stop"
            elif action is Action.OPEN_SERVO:
                self._hatch_open = True

    def take_tray(self) -> None:
        """A patient takes the tray from the open hatch: event 2, three times."""
        assert self._hatch_open, "the hatch is locked"
        self.button = 0
        self._hatch_open = False
        self._events += [Event.HATCH_OPENED] * 3

    def advance(self, dt: float) -> bytes:
        """Move for `dt` seconds and return the telemetry packet sent at its end."""
        left, right, front, back = self.ranges(self.pose)
        moved = 0.0
        if self._motion == "fwd" and front < 20:
            self._motion = "stop"
            self._events += [Event.OBSTACLE] * 3
        if self._motion in ("fwd", "back"):
            moved = self.speed * dt * (1 if self._motion == "fwd" else -1)
            if not self.held:
                self.pose = self.pose.advanced(moved)
        elif self._motion in ("pivot", "spin"):
            turn = math.copysign(min(abs(self._pivot_left), self.turn_rate * dt), self._pivot_left)
            self._pivot_left -= turn
            self._yaw += turn
            self.pose = Pose(self.pose.x, self.pose.y, wrap_angle(self.pose.theta + turn))
            if self._motion == "pivot" and abs(self._pivot_left) < 1e-12:
                self._motion = "stop"
        total = self._carry_cm + moved * 100
        delta = max(-128, min(127, round(total)))
        self._carry_cm = total - delta
        imu = (round(math.degrees(self._yaw)) + 32768) % 65536 - 32768
        event = self._events.pop(0) if self._events else Event.NONE
        return Telemetry(
            min(left, 255), min(right, 255), min(front, 255), min(back, 255), imu, self.button, event, delta,
            self.battery,
        ).to_bytes()

    @property
    def moving(self) -> bool:
        """Whether the wheels turn."""
        return self._motion != "stop"


def camera(markers: Iterable[Marker], max_range: float = 2.5, fov: float = math.radians(60)):
    """An exact forward camera: markers in range and field of view whose face is toward the robot."""
    markers = tuple(markers)

    def see(pose: Pose) -> list[Detection]:
        seen = []
        for m in markers:
            rng = math.hypot(m.x - pose.x, m.y - pose.y)
            bearing = wrap_angle(math.atan2(m.y - pose.y, m.x - pose.x) - pose.theta)
            facing_us = math.cos(m.facing - math.atan2(pose.y - m.y, pose.x - m.x)) > 0.5
            if 0.3 <= rng <= max_range and abs(bearing) <= fov / 2 and facing_us:
                seen.append(Detection(m.id, rng, bearing, wrap_angle(m.facing - math.pi - pose.theta)))
        return seen

    return see
