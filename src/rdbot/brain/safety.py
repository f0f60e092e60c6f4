"""Safety behaviour (SPEC §4): wait for an obstacle or a stall to end, evade the freer way, or hold."""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass
from typing import Protocol

from rdbot.brain.config import BrainConfig
from rdbot.brain.events import NavEvent, NavNotice
from rdbot.geometry import wrap_angle
from rdbot.protocol import Action, Command
from rdbot.protocol.sensed import NO_ECHO_M

STOP = Command(Action.STOP)
HEARTBEAT = Command(Action.HEARTBEAT)
CRUISE = Command(Action.FWD)  # argument 0: the base's cruise PWM
REVERSE = Command(Action.BACK)  # argument 0: the base's cruise PWM


class Ranging(Protocol):
    """The base's four ultrasonic distances, metres: a `Ranges`, or a telemetry packet (`Sensed`) as it is."""

    @property
    def left(self) -> float: ...

    @property
    def right(self) -> float: ...

    @property
    def front(self) -> float: ...

    @property
    def back(self) -> float: ...


@dataclass(frozen=True, slots=True)
class Ranges:
    """The base's four ultrasonic distances, metres."""

    left: float
    right: float
    front: float
    back: float


OPEN_RANGES = Ranges(NO_ECHO_M, NO_ECHO_M, NO_ECHO_M, NO_ECHO_M)  # no echo on any side: the open floor


class GuardPhase(enum.Enum):
    """Where the guard is in its behaviour; CLEAR means the pilot drives."""

    CLEAR = "clear"
    WAITING = "waiting"  # stopped before an obstacle, waiting for it to move
    BACKING = "backing"  # after a stall: backing off what holds the robot, watching the back
    PIVOTING = "pivoting"  # evasion: turning 90° toward the freer side
    ADVANCING = "advancing"  # evasion: a short drive forward, watching the front
    HOLDING = "holding"  # repeated evasions without progress: staff alerted, waiting for the way to clear


@dataclass(frozen=True, slots=True)
class GuardStep:
    """The guard's command for this step (None: it is done, the pilot drives) and its notices."""

    command: Command | None
    notices: tuple[NavNotice, ...] = ()


class ObstacleGuard:
    """The obstacle behaviour as a small state machine driven by ranges, heading and time."""

    def __init__(self, config: BrainConfig) -> None:
        self._config = config
        self._phase = GuardPhase.CLEAR
        self._since = 0.0
        self._clear_since: float | None = None
        self._pivot_from = 0.0
        self._pivot_target = 0.0
        self._looked_at = 0.0  # the last look-around pivot of a hold
        self._stalled = False  # the wait is for a stall: a clear front does not end it
        self._side = "left"  # the side of the current evasion pivot
        self._evasions: deque[tuple[float, float]] = deque()  # (time, distance to goal then)

    @property
    def phase(self) -> GuardPhase:
        """The current phase."""
        return self._phase

    @property
    def active(self) -> bool:
        """Whether the guard, not the pilot, commands the base."""
        return self._phase is not GuardPhase.CLEAR

    @property
    def for_stall(self) -> bool:
        """Whether the current behaviour answers a stall (what holds the robot is at its body)."""
        return self.active and self._stalled

    def blocked(self, ranges: Ranging) -> bool:
        """Whether the front reading is inside the base's stopping distance."""
        return ranges.front < self._config.obstacle_m

    def reset(self) -> None:
        """Forget the current behaviour and the evasion history (a new destination)."""
        self._phase = GuardPhase.CLEAR
        self._evasions.clear()

    def trigger(self, ranges: Ranging, now: float) -> tuple[NavNotice, ...]:
        """The base stopped before an obstacle: wait for it to move (ignored while already handling one)."""
        if self._phase not in (GuardPhase.CLEAR, GuardPhase.ADVANCING):
            return ()
        self._enter(GuardPhase.WAITING, now)
        self._stalled = False
        near, side = min((ranges.left, "on the left"), (ranges.right, "on the right"))
        where = f"{ranges.front:.2f} m ahead"
        if ranges.front >= self._config.clear_m and near < self._config.side_clear_m:  # the base's side stop
            where = f"{near:.2f} m {side}"
        return (NavNotice(NavEvent.OBSTACLE, f"obstacle {where}: stopped, waiting"),)

    def stalled(self, now: float) -> bool:
        """The robot is held in place (see `rdbot.brain.stall`): wait, back off, evade; False if busy."""
        if self._phase not in (GuardPhase.CLEAR, GuardPhase.ADVANCING):
            return False
        self._enter(GuardPhase.WAITING, now)
        self._stalled = True
        return True

    def step(self, ranges: Ranging, heading: float, to_goal_m: float, now: float) -> GuardStep:
        """One navigation step while active; `to_goal_m` measures progress between evasions."""
        self._track_clear(ranges, now)
        if self._phase is GuardPhase.WAITING:
            return self._wait(ranges, heading, to_goal_m, now)
        if self._phase is GuardPhase.BACKING:
            return self._back(ranges, heading, now)
        if self._phase is GuardPhase.PIVOTING:
            return self._pivot(ranges, heading, now)
        if self._phase is GuardPhase.ADVANCING:
            return self._advance(ranges, now)
        if self._phase is GuardPhase.HOLDING:
            return self._hold(ranges, now)
        return GuardStep(None)

    def _enter(self, phase: GuardPhase, now: float) -> None:
        self._phase = phase
        self._since = self._looked_at = now
        self._clear_since = None  # each phase needs its own clear spell

    def _done(self, event: NavEvent, detail: str) -> GuardStep:
        self._phase = GuardPhase.CLEAR
        return GuardStep(None, (NavNotice(event, detail),))

    def _track_clear(self, ranges: Ranging, now: float) -> None:
        c = self._config
        if ranges.front < c.clear_m or ranges.left < c.side_clear_m or ranges.right < c.side_clear_m:
            self._clear_since = None
        elif self._clear_since is None:
            self._clear_since = now

    def _clear_for(self, now: float) -> bool:
        return self._clear_since is not None and now - self._clear_since >= self._config.clear_s

    def _wait(self, ranges: Ranging, heading: float, to_goal_m: float, now: float) -> GuardStep:
        c = self._config
        if not self._stalled and self._clear_for(now):
            return self._done(NavEvent.CLEARED, "the way cleared: driving on")
        if now - self._since < c.obstacle_wait_s:
            return GuardStep(HEARTBEAT)
        while self._evasions and now - self._evasions[0][0] > c.evade_window_s:
            self._evasions.popleft()
        if len(self._evasions) >= c.evade_limit and self._evasions[0][1] - to_goal_m < c.progress_m:
            self._enter(GuardPhase.HOLDING, now)
            detail = (
                f"{len(self._evasions)} evasions in {c.evade_window_s:.0f} s without getting"
                f" {c.progress_m:.1f} m closer: holding until the way clears"
            )
            return GuardStep(STOP, (NavNotice(NavEvent.HOLDING, detail),))
        self._evasions.append((now, to_goal_m))
        if self._stalled and ranges.back >= c.clear_m:
            self._enter(GuardPhase.BACKING, now)
            detail = f"still held after {c.obstacle_wait_s:.0f} s: backing off, then evading"
            return GuardStep(REVERSE, (NavNotice(NavEvent.EVADING, detail),))
        step = self._start_pivot(ranges, heading, now)
        detail = (
            f"still blocked after {c.obstacle_wait_s:.0f} s: evading {self._side}"
            f" (left {ranges.left:.2f} m, right {ranges.right:.2f} m)"
        )
        return GuardStep(step, (NavNotice(NavEvent.EVADING, detail),))

    def _start_pivot(self, ranges: Ranging, heading: float, now: float) -> Command:
        self._side, pivot = self._freer_side(ranges)
        self._pivot_from = heading
        self._pivot_target = math.radians(self._config.evade_pivot_deg) * (
            1.0 if pivot.action is Action.RIGHT else -1.0
        )
        self._enter(GuardPhase.PIVOTING, now)
        return pivot

    def _back(self, ranges: Ranging, heading: float, now: float) -> GuardStep:
        """Back off for `evade_advance_s` (while the back is clear), then pivot toward the freer side."""
        if ranges.back >= self._config.clear_m and now - self._since < self._config.evade_advance_s:
            return GuardStep(REVERSE)
        return GuardStep(self._start_pivot(ranges, heading, now))

    def _freer_side(self, ranges: Ranging) -> tuple[str, Command]:
        """The side with more room (left on a tie) and the pivot toward it (LEFT: counter-clockwise)."""
        angle = round(self._config.evade_pivot_deg)
        if ranges.left >= ranges.right:
            return "left", Command(Action.LEFT, angle)
        return "right", Command(Action.RIGHT, angle)

    def _pivot(self, ranges: Ranging, heading: float, now: float) -> GuardStep:
        c = self._config
        turned = wrap_angle(heading - self._pivot_from)
        done = abs(turned - self._pivot_target) <= math.radians(c.pivot_tolerance_deg)
        if not done and now - self._since < c.pivot_timeout_s:
            return GuardStep(HEARTBEAT)
        if ranges.front < c.clear_m:
            return self._done(NavEvent.EVADED, "pivoted, no room to advance: replanning from here")
        self._enter(GuardPhase.ADVANCING, now)
        return GuardStep(CRUISE)

    def _advance(self, ranges: Ranging, now: float) -> GuardStep:
        if ranges.front >= self._config.clear_m and now - self._since < self._config.evade_advance_s:
            return GuardStep(CRUISE)
        return self._done(NavEvent.EVADED, "evasion done: replanning from here")

    def _hold(self, ranges: Ranging, now: float) -> GuardStep:
        """Stand still; after each `hold_min_s` resume if the front is clear, else look the freer way."""
        period = self._config.hold_min_s
        if now - self._since < period:
            return GuardStep(HEARTBEAT)
        if self._clear_for(now):
            return self._done(NavEvent.RESUMED, "the way cleared: resuming")
        if now - self._looked_at < period:
            return GuardStep(HEARTBEAT)
        self._looked_at = now  # a pivot in place pushes into nothing, and may face a clear way
        return GuardStep(self._freer_side(ranges)[1])
