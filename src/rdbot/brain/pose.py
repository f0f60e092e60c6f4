"""Pose keeping: the estimate from odometry, walls and markers, what the base is carrying out, the saved pose.

`PoseKeeper` owns the localiser and the wall matcher. Each packet's turn and distance move the
estimate (with the distance of packets lost on a seed-form line guessed from the drive's running
speed); a straight packet along walls may correct it; a marker sighting recalibrates it. It
follows the motions sent to the base (a pivot runs to its end, a drive until the base's
watchdog, brain or no brain) so that the pose it saves is where the base leaves the robot, and
saves with it the base's counters (IMU yaw, odometer) as they will stand there. A resumed keeper
compares them with the first packet's (`unseen_motion`): the difference is what the base did while
no brain watched - more or less than foreseen (the new brain came sooner than the watchdog, or
cut a pivot short) - and moves the resumed estimate by it (`Localiser.reconcile`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from rdbot.brain.config import BrainConfig
from rdbot.geometry import Detection, Pose, wrap_angle
from rdbot.locate import Localiser, MarkerLike, Recalibration, SavedPose, Uncertainty
from rdbot.locate.walls import WallMatcher
from rdbot.mission import MissionState
from rdbot.protocol import Action, Command
from rdbot.protocol.sensed import Sensed, odometer_step_m, yaw_step
from rdbot.vocab import Record

_SAVE_MOVED_M = 0.01  # the saved pose is rewritten only once the estimate has moved this far...
_SAVE_TURNED = math.radians(1.0)  # ...or turned this much
_PIVOTS = {Action.RIGHT: 1.0, Action.LEFT: -1.0}  # the way each pivot turns θ
_MOTIONS = frozenset({*_PIVOTS, Action.FWD, Action.BACK, Action.STOP, Action.UNLOCK})  # each ends the last
_CRUISE_SMOOTHING = 0.1  # weight of each packet in the running odometry per packet of a drive
_STRAIGHT = math.radians(1.0)  # a packet turning at most this much (one IMU degree) goes straight


class PoseKeeper:
    """The pose estimate (`localiser`'s, corrected along `walls`) and its saving; see the module docstring."""

    def __init__(
        self, config: BrainConfig, localiser: Localiser, walls: WallMatcher, *,
        resumed: SavedPose | None = None,
    ) -> None:
        """`resumed`: the saved pose `localiser` was resumed from, reconciled with the first packet."""
        self._config = config
        self._localiser = localiser
        self._walls = walls
        self._resumed = resumed
        self._last: Sensed | None = None  # the last packet (its yaw and odometer are the base's counters)
        # The most lost packets a drive can have covered: the base stops at its watchdog.
        self._lost_cap = round(config.base_watchdog_s / config.telemetry_period_s)
        # The pose last saved, the state then and the base's counters saved with it.
        self._saved: tuple[Pose, MissionState, tuple[float, float | None] | None] | None = None
        self._next_save = 0.0
        self._save_now = False
        self._pivot_to: tuple[float, float] | None = None  # a pivot under way: (heading it ends at, its way)
        self._driving = False  # FWD was the last motion sent: the base drives on until its watchdog
        self._base_driving = False  # FWD was the last motion sent while telemetry came: the base heard it
        self._cruise_m = 0.0  # metres per telemetry packet while driving forward (the base's own time)

    @property
    def pose(self) -> Pose:
        """The current estimate."""
        return self._localiser.pose

    @property
    def uncertainty(self) -> Uncertainty:
        """The estimate's 1-sigma errors now."""
        return self._localiser.uncertainty

    @property
    def position_error_m(self) -> float:
        """The estimate's 1-sigma position error now, metres (`uncertainty.position_m` alone)."""
        return self._localiser.position_error_m

    @property
    def confirmed(self) -> bool:
        """False from a resume until the first marker fix."""
        return self._localiser.confirmed

    @property
    def reconciling(self) -> bool:
        """True from a resume until the first packet: the saved pose waits to be moved by what the base
        did unseen (a marker fix before then would be moved by it too)."""
        return self._resumed is not None

    # -- moving the estimate ----------------------------------------------------------------------

    def odometry(self, packet: Sensed, now: float) -> Pose:
        """Move the estimate by one packet's turn and distance (plus the guessed distance of lost ones).

        The first packet after a resume first moves it by what the base did unseen (`unseen_motion`).
        """
        if self._resumed is not None:
            turn, distance = unseen_motion(self._resumed, packet)
            self._resumed = None
            if turn is not None:
                self._localiser.reconcile(turn, distance)
        self._last = packet
        delta = packet.delta
        guessed = 0.0  # lost packets on a seed-form line: the drive covered its distance per packet
        if not packet.recovered and self._base_driving:  # a STOP sent into the silence went with the line
            guessed = min(packet.lost, self._lost_cap) * self._cruise_m
        pose = self._localiser.update(packet.turn, delta + guessed, now, guessed_m=guessed)
        if self._driving:  # per packet: a checked packet after a loss carries the lost ones' distance too
            self._cruise_m += _CRUISE_SMOOTHING * (delta / (1 + packet.lost) - self._cruise_m)
        return pose

    def hold(self, held: Pose) -> Pose:
        """Take the estimate back to `held`'s position (odometry counted while nothing moved)."""
        return self._localiser.take_back(held.x, held.y)

    def match_walls(self, packet: Sensed, pose: Pose) -> Pose:
        """Correct the estimate from the side and front ranges when `packet` drove straight ahead."""
        delta = packet.delta
        if delta <= 0 or abs(packet.turn) > _STRAIGHT:
            return pose
        spread = self._localiser.position_error_m
        fix = self._walls.correction(
            pose, packet.left, packet.right, packet.front,
            driven_m=delta, along_tolerance_m=max(0.3, 2.0 * spread),
        )
        return pose if fix is None else self._localiser.shift(fix.dx, fix.dy, fix.dtheta)

    def recalibrate(
        self, detection: Detection, markers: Mapping[int, MarkerLike], now: float
    ) -> Recalibration:
        """Correct the estimate from a marker sighting (ValueError/AttributeError for an unusable one)."""
        return self._localiser.recalibrate(detection, markers, now)

    # -- what the base carries out, and the saved pose --------------------------------------------

    def coast(self, silence_s: float, front_m: float) -> None:
        """While telemetry is lost (`silence_s` since the last packet): a drive the base heard goes on."""
        if self._base_driving:
            self._localiser.coast(self._coast_m(silence_s, front_m))

    def commanded(self, commands: Sequence[Command], *, heard: bool = True) -> None:
        """Follow what the base is carrying out, which it ends on its own, brain or no brain.

        `heard`: telemetry is coming; a command sent while it is lost is likely lost too (a cut line
        loses both ways), so the drive the base carries out stays the last one sent while heard.
        """
        if not commands and self._pivot_to is None:
            return
        theta = self._localiser.pose.theta
        for command in commands:
            if command.action not in _MOTIONS:
                continue  # HEARTBEAT, the LCD, the hatch: the base carries on
            way = _PIVOTS.get(command.action)
            driving = command.action is Action.FWD
            self._save_now |= way is not None or (driving and not self._driving)
            self._driving = driving
            if heard:
                self._base_driving = driving
            self._pivot_to = None
            if way is not None:
                self._pivot_to = (wrap_angle(theta + way * math.radians(command.arg)), way)
        if self._pivot_to is not None:
            heading, way = self._pivot_to
            rest = wrap_angle(heading - theta)
            if abs(rest) < math.pi / 2 and way * rest <= 0.0:  # turned as far (or further: the wheels' lag)
                self._pivot_to = None

    def save(self, now: float, state: MissionState, front_m: float) -> Record | None:
        """A "pose" record at most every `pose_save_s` while the estimate changes, at once on a state change.

        The pose saved is where the base leaves the robot if no command follows (saved at once when a
        pivot or a drive starts): a brain that hangs or dies leaves the base to finish a pivot and to
        drive on until its watchdog, and a successor starting from the pose of before would be off by
        all of it (90° at the kitchen's first pivot, a metre along a corridor). `front_m` is the
        front ranger's last reading (a drive stops before what is ahead).
        """
        saved = self._saved
        if saved is not None and not self._save_now and state == saved[1] and now < self._next_save:
            return None  # the common case, decided before any pose is worked out
        pose, turn, ahead_m = self._left_at(front_m)
        counters = self._counters_at(turn, ahead_m)
        if saved is not None and not self._save_now:
            last = saved[0]
            turned = abs(wrap_angle(pose.theta - last.theta))
            moved = pose.distance_to(last) >= _SAVE_MOVED_M or turned >= _SAVE_TURNED
            if state == saved[1] and not moved and not _counted(saved[2], counters):
                return None
        self._saved = (pose, state, counters)
        self._save_now = False
        self._next_save = now + self._config.pose_save_s
        sigma = self._localiser.uncertainty
        yaw, odometer = (None, None) if counters is None else counters
        return Record("pose", SavedPose(pose, sigma.position_m, sigma.heading, yaw, odometer).as_data(), now)

    def _left_at(self, front_m: float) -> tuple[Pose, float, float]:
        """Where the base leaves the robot on its own: a pivot at its end, a drive at its watchdog or before
        what is ahead (the odometry per packet, in the base's own time, the same whatever the clocks);
        with the turn and the metres from the last packet there (a drive's include its coast so far)."""
        pose = self._localiser.pose
        coasted = self._localiser.coasted_m
        if self._pivot_to is not None:
            heading = self._pivot_to[0]
            return Pose(pose.x, pose.y, heading), wrap_angle(heading - pose.theta), coasted
        if not self._driving:
            return pose, 0.0, coasted
        reach = max(0.0, self._coast_m(self._config.base_watchdog_s, front_m) - coasted)
        left = Pose(pose.x + reach * math.cos(pose.theta), pose.y + reach * math.sin(pose.theta), pose.theta)
        return left, 0.0, coasted + reach

    def _counters_at(self, turn: float, ahead_m: float) -> tuple[float, float | None] | None:
        """The base's counters `turn` and `ahead_m` on from the last packet's (None before any packet)."""
        last = self._last
        if last is None:
            return None
        odometer = last.odometer
        return last.yaw + turn, None if odometer is None else odometer + ahead_m

    def _coast_m(self, seconds: float, front_m: float) -> float:
        """Metres a drive goes on by itself in `seconds` without a command: the odometry per packet times
        the packets (the base's own clock), until the base's watchdog, never past the front reading
        `front_m` less `obstacle_m`."""
        c = self._config
        packets = min(seconds, c.base_watchdog_s) / c.telemetry_period_s
        return max(0.0, min(self._cruise_m * packets, front_m - c.obstacle_m))


def unseen_motion(saved: SavedPose, packet: Sensed) -> tuple[float | None, float | None]:
    """What the base did between `saved` and the first packet a resumed brain hears: turn and distance.

    Each is the difference of the base's counters (radians within ±π, metres within ±1.28 m), or None
    where it cannot be known: not saved (a store of before, the seed form's odometer), or a base that
    restarted meanwhile, whose counters began again from 0 - then neither is (the saved pose's own
    guess stands). A base restarted shows it in either of two ways: the seed telemetry form where
    the saved odometer says the checked one was spoken (a base forgets the checked-form latch only by
    restarting, and the new brain has sent nothing yet), or counters fresh from the start (yaw 0,
    odometer 0 or none). The second also takes a base that truly turned back to 0 for a restarted one,
    which costs only today's guess.
    """
    if saved.base_yaw is None:
        return None, None
    fresh = packet.yaw == 0.0 and not packet.odometer
    if fresh or (saved.base_odometer_m is not None and packet.odometer is None):
        return None, None
    turn = yaw_step(saved.base_yaw, packet.yaw)
    if saved.base_odometer_m is None or packet.odometer is None:
        return turn, None
    return turn, odometer_step_m(saved.base_odometer_m, packet.odometer)


def _counted(saved: tuple[float, float | None] | None, now: tuple[float, float | None] | None) -> bool:
    """Whether the base's counters moved from those saved (a degree, a centimetre) when the pose did not:
    a stall's odometry taken back, a restarted base's counters; the saved ones must go with the pose."""
    if saved is None or now is None:
        return saved is not now
    if abs(yaw_step(saved[0], now[0])) >= _SAVE_TURNED:
        return True
    if saved[1] is None or now[1] is None:
        return (saved[1] is None) is not (now[1] is None)
    return abs(odometer_step_m(saved[1], now[1])) >= _SAVE_MOVED_M
