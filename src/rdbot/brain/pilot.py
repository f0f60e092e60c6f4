"""The pilot: drives to a destination marker's calibrated pose, confirms arrival by the marker, stays safe.

Plans on the site's inflated coarse grid (astar + smoothed waypoints), follows the path with the
nav follower, replans every `replan_s` and after every evasion, hands the base to the obstacle
guard when the front closes in, and at the goal looks for the destination marker before it says
"arrived". Sans-I/O: pose, ranges, sightings and time in; one command per step and notices out.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from rdbot.brain.config import BrainConfig
from rdbot.brain.events import NavEvent, NavNotice
from rdbot.brain.safety import HEARTBEAT, STOP, GuardPhase, ObstacleGuard, Ranging
from rdbot.geometry import Pose, wrap_angle
from rdbot.nav import FollowerConfig, PathFollower
from rdbot.nav.grid import inflate
from rdbot.protocol import Action, Command

if TYPE_CHECKING:
    from rdbot.nav.alt import GridCache

Point = tuple[float, float]
Cell = tuple[int, int]


class GridLike(Protocol):
    """What the pilot needs of the site's coarse grid (`rdbot.nav.CoarseGrid`)."""

    @property
    def walls(self) -> np.ndarray: ...

    @property
    def blocked(self) -> np.ndarray: ...

    @property
    def cell_size_m(self) -> float: ...

    @property
    def robot_radius_m(self) -> float: ...

    def cell_of(self, x: float, y: float) -> Cell: ...

    def center_of(self, row: int, col: int) -> Point: ...


class FollowerLike(Protocol):
    """What the pilot needs of a path follower (the nav package's `PathFollower`)."""

    @property
    def current_index(self) -> int: ...

    @property
    def remaining_m(self) -> float: ...

    def set_path(self, points: Sequence[Point]) -> None: ...

    def step(self, pose: Pose, now: float) -> Command | None: ...


class PilotPhase(enum.Enum):
    """What the pilot is doing."""

    IDLE = "idle"  # no destination
    DRIVING = "driving"  # following the path (the obstacle guard may have the base)
    NO_PATH = "no_path"  # the destination is unreachable from here: stopped, retrying
    ALIGNING = "aligning"  # at the goal, turning to the calibrated heading to face the marker
    SCANNING = "scanning"  # at the goal, turning a little each way to find the marker
    ARRIVED = "arrived"  # the marker confirmed the arrival
    UNCONFIRMED = "unconfirmed"  # at the goal without the marker: staff told, standing by


@dataclass(frozen=True, slots=True)
class PilotStep:
    """One navigation step: the command for the base and what happened."""

    command: Command
    notices: tuple[NavNotice, ...] = ()


_STANDING = frozenset({PilotPhase.IDLE, PilotPhase.ARRIVED, PilotPhase.UNCONFIRMED})


class Pilot:
    """Drives to one destination at a time; see the module docstring."""

    def __init__(
        self, grid: GridLike, config: BrainConfig | None = None, follower: FollowerLike | None = None
    ) -> None:
        self._grid = grid
        self._plans: GridCache | None = None  # landmarks of the grids planned on again (from the first plan)
        self._config = c = config or BrainConfig()
        margins = (c.clearance_m, c.clearance_m / 2)  # widest first: the path keeps to corridor middles
        wide = [inflate(grid.walls, (grid.robot_radius_m + m) / grid.cell_size_m) for m in margins]
        self._grids = (*wide, grid.blocked)
        rows, cols = grid.blocked.shape
        self._cell_y, self._cell_x = ((np.indices((rows, cols)) + 0.5) * grid.cell_size_m)
        self._marks: list[tuple[float, np.ndarray]] = []  # (until, cells) of obstacles met on the way
        self._follower = follower or PathFollower(FollowerConfig(step_s=c.nav_step_s, reach_m=c.goal_reach_m))
        self._guard = ObstacleGuard(self._config)
        self._phase = PilotPhase.IDLE
        self._marker: int | None = None
        self._goal: Pose | None = None
        self._path: tuple[Point, ...] = ()  # empty until planned
        self._replan_at = 0.0
        self._since = 0.0
        self._seen_at: float | None = None
        self._scans_sent = 0
        self._turn_sent = (0.0, Pose(0.0, 0.0, 0.0), 0.0)  # the last aligning pivot: |error| deg, pose, time
        self._no_path_told = False

    @property
    def phase(self) -> PilotPhase:
        """The current phase."""
        return self._phase

    @property
    def marker(self) -> int | None:
        """The destination marker, or None."""
        return self._marker

    @property
    def goal(self) -> Pose | None:
        """The destination's calibrated pose, or None."""
        return self._goal

    @property
    def path(self) -> tuple[Point, ...]:
        """The waypoints still ahead, metres (empty when not driving)."""
        if self._phase is not PilotPhase.DRIVING:
            return ()
        return self._path[self._follower.current_index :]

    @property
    def remaining_m(self) -> float | None:
        """Metres left along the path, None when not driving a planned path."""
        return self._follower.remaining_m if self.path else None

    @property
    def guard_phase(self) -> GuardPhase:
        """What the obstacle guard is doing."""
        return self._guard.phase

    @property
    def moving(self) -> bool:
        """Whether the robot is under way (so its pose changes)."""
        return self._phase not in _STANDING and self._phase is not PilotPhase.NO_PATH

    def go_to(self, marker_id: int, goal: Pose, now: float) -> None:
        """Set off for `marker_id`, standing at `goal`; plans at the next step."""
        self._marker, self._goal = marker_id, goal
        self._guard.reset()
        self._seen_at = None
        self._no_path_told = False
        self._enter(PilotPhase.DRIVING, now)
        self._path = ()
        self._replan_at = now

    def stand(self) -> None:
        """No destination any more: stand still."""
        self._marker = self._goal = None
        self._guard.reset()
        self._path = ()
        self._phase = PilotPhase.IDLE

    def replan_soon(self, now: float) -> None:
        """Replan at the next step (the pose jumped, or the link came back)."""
        self._replan_at = min(self._replan_at, now)

    def saw(self, marker_id: int, range_m: float | None, pose: Pose, now: float) -> None:
        """A marker sighting (after recalibration): the destination's counts when near the goal."""
        if marker_id != self._marker or self._goal is None:
            return
        if range_m is not None and range_m > self._config.marker_range_m:
            return
        if pose.distance_to(self._goal) <= self._config.near_goal_m:
            self._seen_at = now

    def obstacle(self, ranges: Ranging, now: float) -> tuple[NavNotice, ...]:
        """The base reported an emergency stop before an obstacle."""
        if self._phase is not PilotPhase.DRIVING:
            return ()
        return self._guard.trigger(ranges, now)

    def stalled(self, now: float) -> bool:
        """The robot is held in place while driving: the guard waits, backs off and evades; False if not."""
        return self._phase is PilotPhase.DRIVING and self._guard.stalled(now)

    def step(self, pose: Pose, ranges: Ranging, now: float, *, placed: bool = True) -> PilotStep:
        """One navigation step (every `nav_step_s`): exactly one command for the base.

        `placed`: whether `pose` can place on the map an obstacle met now (False for a resumed brain
        until its first marker: the robot moved while no brain watched).
        """
        if self._phase in _STANDING:
            if self._phase is PilotPhase.UNCONFIRMED and self._confirmed(now):
                return self._arrive(now)
            return PilotStep(HEARTBEAT)
        if self._phase is PilotPhase.DRIVING:
            return self._drive(pose, ranges, now, placed)
        if self._phase is PilotPhase.NO_PATH:
            if now < self._replan_at:
                return PilotStep(HEARTBEAT)
            self._phase = PilotPhase.DRIVING
            return self._drive(pose, ranges, now, placed)
        if self._confirmed(now):
            return self._arrive(now)
        if self._phase is PilotPhase.ALIGNING:
            return self._align(pose, now)
        return self._scan(now)

    # -- driving ---------------------------------------------------------------------------------------

    def _drive(self, pose: Pose, ranges: Ranging, now: float, placed: bool) -> PilotStep:
        notices: tuple[NavNotice, ...] = ()
        if self._guard.active:
            guarded = self._guard.step(ranges, pose.theta, self._to_goal(pose), now)
            if placed and any(n.event is NavEvent.EVADING for n in guarded.notices):
                self._remember(pose, 0.0 if self._guard.for_stall else ranges.front, now)
            if guarded.command is not None:
                return PilotStep(guarded.command, guarded.notices)
            notices = guarded.notices
            self._replan_at = now  # after every evasion, and whenever the guard hands back
        if self._path and pose.distance_to(Pose(*self._path[-1])) <= self._config.goal_reach_m:
            return self._reached(pose, now, notices)
        if self._guard.blocked(ranges):
            return PilotStep(STOP, notices + self._guard.trigger(ranges, now))
        if not self._path or now >= self._replan_at:
            planned = self._plan(pose, now)
            notices += () if planned is None else (planned,)
        if not self._path:
            return PilotStep(STOP, notices)
        return PilotStep(self._follower.step(pose, now) or HEARTBEAT, notices)

    def _plan(self, pose: Pose, now: float) -> NavNotice | None:
        """Plan from `pose`; a notice for a new path or for the first failure, None otherwise."""
        assert self._goal is not None
        self._replan_at = now + self._config.replan_s
        try:
            start = self._grid.cell_of(pose.x, pose.y)
            goal = self._grid.cell_of(self._goal.x, self._goal.y)
            corners = self._route(start, goal, now)
        except ValueError as exc:  # NoPath, PathTooLong, a pose off the map
            self._phase = PilotPhase.NO_PATH
            self._path = ()
            if self._no_path_told:
                return None
            self._no_path_told = True
            return NavNotice(NavEvent.NO_PATH, f"no way to marker {self._marker}: {exc}; retrying")
        self._no_path_told = False
        points = [self._grid.center_of(r, c) for r, c in corners]
        if tuple(corners[-1]) == tuple(goal):
            points[-1] = (self._goal.x, self._goal.y)  # end on the pose itself, not its cell
        if len(points) > 1 and math.dist(points[0], (pose.x, pose.y)) <= self._config.goal_reach_m:
            points = points[1:]  # already in the start cell; one snapped clear of the walls is driven to
        self._path = _densified((pose.x, pose.y), points, self._config.waypoint_spacing_m)
        self._follower.set_path(self._path)
        length = path_length((pose.x, pose.y), self._path)
        detail = f"{len(self._path)} waypoints, {length:.1f} m to marker {self._marker}"
        return NavNotice(NavEvent.PLANNED, detail)

    def _route(self, start: Cell, goal: Cell, now: float) -> list[Cell]:
        """Waypoint cells on the widest-cleared grid that has a way (`clearance_m`, half, none).

        Obstacles met on the way are avoided while remembered, if another way exists at all.
        """
        self._marks = [(until, cells) for until, cells in self._marks if until > now]
        grids = list(self._grids)
        if self._marks:
            met = np.logical_or.reduce([cells for _, cells in self._marks])
            grids = [blocked | met for blocked in self._grids] + grids
        from rdbot.nav.planner import NoPath  # the planner (numba) loads with the first plan, not at start

        *first, last = grids
        for blocked in first:
            try:
                return self._corners(blocked, start, goal)
            except NoPath:
                continue
        return self._corners(last, start, goal)

    def _remember(self, pose: Pose, front_m: float, now: float) -> None:
        """Mark the obstacle that made the robot evade, so that the replan looks for another way.

        Only while the pose can place it (see `step`): a mark put where the robot merely believes it
        met something can close the corridor it truly has to take (a resumed brain 96° off met a
        wall, marked the open corridor to the room and drove round the floor). Unmarked, the obstacle
        met again counts toward the guard's hold like any other.
        """
        c = self._config
        reach = front_m + c.obstacle_mark_m
        x, y = pose.x + reach * math.cos(pose.theta), pose.y + reach * math.sin(pose.theta)
        cells = np.hypot(self._cell_x - x, self._cell_y - y) <= c.obstacle_mark_m + self._grid.robot_radius_m
        self._marks.append((now + c.obstacle_memory_s, cells))

    def _corners(self, blocked: np.ndarray, start: Cell, goal: Cell) -> list[Cell]:
        from rdbot.nav.alt import GridCache
        from rdbot.nav.planner import astar_cells
        from rdbot.nav.waypoints import corners

        if self._plans is None:
            self._plans = GridCache()
        cells = astar_cells(blocked, start, goal, self._plans)  # a legal walk: corners skips its checks
        return corners(cells, blocked, smooth=self._config.smooth_path)

    def _to_goal(self, pose: Pose) -> float:
        return pose.distance_to(self._goal) if self._goal is not None else 0.0

    # -- at the goal -----------------------------------------------------------------------------------

    def _reached(self, pose: Pose, now: float, notices: tuple[NavNotice, ...]) -> PilotStep:
        assert self._goal is not None
        reached = notices + (NavNotice(NavEvent.REACHED, f"at marker {self._marker}'s pose by odometry"),)
        if self._confirmed(now):
            return PilotStep(STOP, reached + self._arrive(now).notices)
        self._enter(PilotPhase.ALIGNING, now)
        error = math.degrees(wrap_angle(self._goal.theta - pose.theta))
        if abs(error) <= self._config.pivot_tolerance_deg:
            self._enter(PilotPhase.SCANNING, now)
            return PilotStep(STOP, reached)
        self._turn_sent = (abs(error), pose, now)
        return PilotStep(_pivot(error), reached)

    def _align(self, pose: Pose, now: float) -> PilotStep:
        """Wait for the pivot to the goal's heading; send it again if the base shows no sign of it.

        A command lost on the line (a checked one that failed its CRC, dropped bytes) would leave the
        robot facing away from the marker it has come to read, and still driving on the FWD before
        it (or on another pivot, ending short): a window of `_RESEND_S` without progress toward the
        heading, or with the robot still moving, means the pivot never arrived, and the rest of the
        turn goes out again.
        """
        assert self._goal is not None
        error = math.degrees(wrap_angle(self._goal.theta - pose.theta))
        c = self._config
        if abs(error) <= c.pivot_tolerance_deg or now - self._since >= c.pivot_timeout_s:
            self._enter(PilotPhase.SCANNING, now)
            return PilotStep(HEARTBEAT)
        error_then, sent_from, sent_at = self._turn_sent
        if now - sent_at < _RESEND_S:
            return PilotStep(HEARTBEAT)
        self._turn_sent = (abs(error), pose, now)  # the next window of progress starts here
        if abs(error) > error_then - _STARTED_DEG or pose.distance_to(sent_from) > _MOVED_M:
            self._since = now  # the pivot's time runs from the one the base will carry out
            return PilotStep(_pivot(error))
        return PilotStep(HEARTBEAT)

    def _scan(self, now: float) -> PilotStep:
        c = self._config
        elapsed = now - self._since
        if elapsed >= c.marker_wait_s:
            self._phase = PilotPhase.UNCONFIRMED
            detail = (
                f"at marker {self._marker}'s pose by odometry, but the marker was not seen"
                f" in {c.marker_wait_s:.0f} s: staff, please check where the robot is"
            )
            return PilotStep(STOP, (NavNotice(NavEvent.NO_MARKER, detail),))
        due = min(len(_SCAN), int(elapsed / (c.marker_wait_s / (len(_SCAN) + 1))))
        if due > self._scans_sent:
            self._scans_sent = due
            return PilotStep(_pivot(_SCAN[due - 1] * c.scan_deg))
        return PilotStep(HEARTBEAT)

    def _confirmed(self, now: float) -> bool:
        return self._seen_at is not None and now - self._seen_at <= self._config.marker_fresh_s

    def _arrive(self, now: float) -> PilotStep:
        self._enter(PilotPhase.ARRIVED, now)
        return PilotStep(STOP, (NavNotice(NavEvent.ARRIVED, f"marker {self._marker} seen: arrived"),))

    def _enter(self, phase: PilotPhase, now: float) -> None:
        self._phase = phase
        self._since = now
        self._scans_sent = 0


_SCAN = (-1.0, 2.0, -1.0)  # scan turns in units of scan_deg: left, right across, back to the middle
_RESEND_S = 0.6  # an aligning pivot that has not begun this long after it was sent was lost
_STARTED_DEG = 5.0  # turned less than this toward the heading: the pivot has not begun
_MOVED_M = 0.05  # moved more than this since: the base is still driving, the pivot never came


def _densified(start: Point, points: Sequence[Point], spacing: float) -> tuple[Point, ...]:
    """The path with segments longer than `spacing` cut evenly, so the follower aims close ahead.

    The follower steers only by pivoting toward its current waypoint: aiming at a corner 20 m away,
    a robot 1 m off the line sees a 3° error and never comes back to it (the base's wall centering
    drifts it to a wall corner, seen in the simulator). Aiming `spacing` ahead, a lateral error of
    spacing · sin(20°) already brings a pivot back toward the line.
    """
    dense: list[Point] = []
    for a, b in zip((start, *points[:-1]), points, strict=True):
        n = max(1, math.ceil(math.dist(a, b) / spacing))
        dense += [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(1, n)]
        dense.append(b)
    return tuple(dense)


def path_length(start: Point, path: Sequence[Point]) -> float:
    """Metres from `start` through every waypoint of `path`."""
    return sum(map(math.dist, (start, *path[:-1]), path))


def _pivot(degrees: float) -> Command:
    """A pivot by `degrees` (positive clockwise, θ increasing): RIGHT, else LEFT."""
    return Command(Action.RIGHT if degrees > 0 else Action.LEFT, max(1, round(abs(degrees))))
