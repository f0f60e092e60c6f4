"""Stall detection: the base has no encoders, so odometry counts on while the robot is held in place.

A stall is FWD or BACK commanded for `stall_s`, the odometry claiming at least `stall_min_m`,
while no ranger changed by more than `stall_noise_m`, the IMU turned at most `stall_turn_deg`,
and the front or the back ranger had an echo (in range, so that real motion would have shown).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rdbot.brain.config import BrainConfig
from rdbot.brain.safety import Ranging
from rdbot.geometry import Pose
from rdbot.protocol import Action, Command
from rdbot.protocol.sensed import NO_ECHO_M

_DRIVES = frozenset({Action.FWD, Action.BACK})
_ENDS = frozenset({Action.STOP, Action.LEFT, Action.RIGHT})
_ECHO_M = NO_ECHO_M - 0.05  # a reading below this had an echo (within 5 cm of "none" is not trusted)
_ROUNDING = 1e-9  # radians: sums of whole degrees converted are not exact


@dataclass(frozen=True, slots=True)
class Stall:
    """A detected stall: where the robot really is (the window's start) and what odometry claimed."""

    since: float
    pose: Pose  # the estimate when the rangers last agreed with the odometry
    claimed_m: float  # distance the odometry counted since, for nothing


class StallDetector:
    """Watches each telemetry packet against the motion commanded; see the module docstring."""

    def __init__(self, config: BrainConfig) -> None:
        self._config = config
        self._turn_limit = math.radians(config.stall_turn_deg) + _ROUNDING  # radians turned: not a stall
        self._driving = False
        self._start: tuple[float, Pose, Ranging] | None = None  # the window: since, pose, ranges then
        self._claimed_m = 0.0
        self._turned = 0.0  # radians, either way

    def commanded(self, command: Command) -> None:
        """A command sent to the base: FWD/BACK start driving, STOP and pivots end it."""
        if command.action in _DRIVES:
            self._driving = True
        elif command.action in _ENDS:
            self._driving = False
            self._start = None

    def observe(self, ranges: Ranging, turn: float, delta_m: float, pose: Pose, now: float) -> Stall | None:
        """One packet: its ranges, IMU turn (radians), odometry delta (m) and the estimate after it."""
        if not self._driving:
            return None
        c = self._config
        start = self._start
        self._claimed_m += abs(delta_m)
        self._turned += abs(turn)
        turned = self._turned > self._turn_limit
        if start is None or turned or _changed(start[2], ranges, c.stall_noise_m):
            self._restart(now, pose, ranges)
            return None
        since, held, _ = start
        if now - since < c.stall_s or self._claimed_m < c.stall_min_m or not _echoes(ranges):
            return None
        stall = Stall(since, held, self._claimed_m)
        self._driving = False
        self._start = None
        return stall

    def _restart(self, now: float, pose: Pose, ranges: Ranging) -> None:
        self._start = (now, pose, ranges)
        self._claimed_m = 0.0
        self._turned = 0.0  # radians, either way


def _changed(a: Ranging, b: Ranging, noise_m: float) -> bool:
    return (abs(a.left - b.left) > noise_m or abs(a.right - b.right) > noise_m
            or abs(a.front - b.front) > noise_m or abs(a.back - b.back) > noise_m)


def _echoes(r: Ranging) -> bool:
    """Whether the front or back ranger sees something, so that driving would change its reading."""
    return r.front < _ECHO_M or r.back < _ECHO_M
