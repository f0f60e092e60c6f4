"""The path follower, sans-I/O: pose + waypoints + time in, the next motion command out (SPEC §3)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from rdbot.geometry import Pose, wrap_angle
from rdbot.protocol import Action, Command

Point = tuple[float, float]

_STOP, _HEARTBEAT = Command(Action.STOP), Command(Action.HEARTBEAT)  # values: one of each serves
_EARLY_S = 1e-9  # a step due at t is still taken at t - 1e-9: float sums of 0.2 s land a hair short


@dataclass(frozen=True, slots=True)
class FollowerConfig:
    """How the follower drives (first firmware's figures by default).

    - step_s: one navigation step every this many seconds;
    - reach_m: a waypoint this close counts as reached;
    - pivot_deg: a heading error above this pivots in place, at or below it drives forward;
    - forward_pwm: FWD's argument, 0 = the base's cruise PWM (180);
    - repivot_deg: while a pivot runs, a new pivot is sent only if the bearing to the waypoint
      moved this much from the one being turned to...
    - stall_deg: ...or if the heading changed less than this over one step (the pivot ended short).
    """

    step_s: float = 0.2
    reach_m: float = 0.30
    pivot_deg: float = 20.0
    forward_pwm: int = 0
    repivot_deg: float = 10.0
    stall_deg: float = 1.0

    def __post_init__(self) -> None:
        for name in ("step_s", "reach_m", "pivot_deg", "repivot_deg", "stall_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < math.inf:
                raise ValueError(f"FollowerConfig.{name} must be a positive finite number, got {value!r}")
        if self.pivot_deg >= 180:
            raise ValueError(f"FollowerConfig.pivot_deg must be below 180 degrees, got {self.pivot_deg}")
        pwm = self.forward_pwm
        if isinstance(pwm, bool) or not isinstance(pwm, int) or not 0 <= pwm <= 255:
            raise ValueError(
                f"FollowerConfig.forward_pwm must be an integer 0..255 (0 = cruise), got {pwm!r}"
            )


def _points(points: Sequence[Point]) -> tuple[Point, ...]:
    checked = []
    for i, point in enumerate(points):
        try:
            x, y = (float(value) for value in point)
        except (TypeError, ValueError):
            raise ValueError(
                f"path point {i} must be an (x, y) pair of numbers in metres, got {point!r}"
            ) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"path point {i} must be finite, got ({x}, {y})")
        checked.append((x, y))
    if not checked:
        raise ValueError("a path needs at least one point (x, y) in metres")
    return tuple(checked)


class PathFollower:
    """Drives through waypoints one 200 ms step at a time; the caller sends what `step` returns.

    Each step returns FWD when the heading error to the current waypoint is at most
    `pivot_deg`, else LEFT/RIGHT by the error in whole degrees (RIGHT = clockwise = toward larger
    θ). While that pivot runs on the base, the next steps return HEARTBEAT (the watchdog stays
    fed, the pivot is not restarted) until the robot is aligned, the bearing moved `repivot_deg`
    away from the pivot's aim, or the heading stopped changing (then the pivot is sent again).
    STOP comes once, when the last waypoint is reached; `step` returns None from then on, and
    between steps. Without a path the follower is `done`.
    """

    def __init__(self, config: FollowerConfig | None = None) -> None:
        self.config = c = config or FollowerConfig()
        # Worked out once, not at every step: the thresholds in radians, the commands that take no angle.
        self._pivot = math.radians(c.pivot_deg)
        self._repivot = math.radians(c.repivot_deg)
        self._stall = math.radians(c.stall_deg)
        self._forward = Command(Action.FWD, c.forward_pwm)
        self._points: tuple[Point, ...] = ()
        self._tail: tuple[float, ...] = ()  # path length from each point to the last
        self._index = 0
        self._pose: Pose | None = None
        self._next_step: float | None = None
        self._pivot_aim: float | None = None
        self._last_theta: float | None = None

    def set_path(self, points: Sequence[Point]) -> None:
        """Follow these map-frame points (metres) from the first; replaces any path, keeps the cadence."""
        checked = _points(points)
        tail = [0.0] * len(checked)
        for i in range(len(checked) - 2, -1, -1):
            tail[i] = tail[i + 1] + math.dist(checked[i], checked[i + 1])
        self._points, self._tail, self._index = checked, tuple(tail), 0
        self._pivot_aim = None

    @property
    def done(self) -> bool:
        """True once the last waypoint was reached (STOP sent), or when no path was ever set."""
        return self._index >= len(self._points)

    @property
    def current_index(self) -> int:
        """Index of the waypoint being driven to; the number of points once done."""
        return self._index

    @property
    def remaining_m(self) -> float:
        """Distance left along the path: to the current waypoint from the last pose seen, then on."""
        if self.done:
            return 0.0
        target = self._points[self._index]
        lead = 0.0 if self._pose is None else math.hypot(target[0] - self._pose.x, target[1] - self._pose.y)
        return lead + self._tail[self._index]

    def step(self, pose: Pose, now: float) -> Command | None:
        """The command for this navigation step, or None if no step is due yet or nothing is left to do."""
        if not (math.isfinite(now) and math.isfinite(pose.x) and math.isfinite(pose.y)
                and math.isfinite(pose.theta)):
            raise ValueError(f"step needs a finite pose and time, got {pose} at now={now}")
        if self.done or (self._next_step is not None and now < self._next_step - _EARLY_S):
            return None
        period = self.config.step_s
        late = self._next_step is None or now - self._next_step >= period
        self._next_step = now + period if late else self._next_step + period
        self._pose = pose
        points, reach = self._points, self.config.reach_m
        while self._index < len(points) and math.hypot(
            points[self._index][0] - pose.x, points[self._index][1] - pose.y
        ) <= reach:
            self._index += 1
        turned = None if self._last_theta is None else abs(wrap_angle(pose.theta - self._last_theta))
        self._last_theta = pose.theta
        if self.done:
            self._pivot_aim = None
            return _STOP
        x, y = points[self._index]
        bearing = math.atan2(y - pose.y, x - pose.x)
        error = wrap_angle(bearing - pose.theta)
        if abs(error) <= self._pivot:
            self._pivot_aim = None
            return self._forward
        if (
            self._pivot_aim is not None
            and abs(wrap_angle(bearing - self._pivot_aim)) < self._repivot
            and turned is not None
            and turned >= self._stall
        ):
            return _HEARTBEAT
        self._pivot_aim = bearing
        return Command(Action.RIGHT if error > 0 else Action.LEFT, round(math.degrees(abs(error))))
