"""Dead reckoning from the base's telemetry, recalibrated on markers, with its own uncertainty."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from rdbot.geometry import Detection, Pose, wrap_angle
from rdbot.locate.markers import (
    MarkerLike,
    Recalibration,
    RecalKind,
    check_detection,
    sighted_heading,
    sighted_position,
)
from rdbot.locate.scale import Leg, OdometryScale

_NO_COAST = (0.0, 0.0, 0.0)  # no provisional drive (`Localiser.coast`): dx, dy, metres


@dataclass(frozen=True, slots=True)
class LocaliserConfig:
    """How fast the estimate's 1-sigma errors grow, and what a marker fix resets them to."""

    position_per_m: float = 0.05  # position sigma grows 5 cm per metre travelled since the last fix
    heading_per_rad: float = 0.02  # gyro scale error: heading sigma per radian turned
    heading_per_s: float = math.radians(0.05)  # gyro bias drift: heading sigma per second
    id_only_position_m: float = 0.20  # the calibrated pose is where the robot *should* stand
    id_only_heading: float = math.radians(5.0)
    measured_position_m: float = 0.05  # range and bearing measured by the camera
    measured_heading: float = math.radians(3.0)  # heading from the measured yaw
    # Odometry scale learning: the base has no encoders and each robot's wheels differ by a few %.
    scale_sigma: float = 0.03  # 1-sigma of the scale before any lesson (each wheel's gain, a few %)
    scale_sigma_floor: float = 0.002  # the scale's sigma never falls below this: it goes on learning
    slip_m_per_sqrt_m: float = 0.01  # wheel slip: a drive's distance is off by this times sqrt(metres)
    scale_gate: float = 3.0  # a lesson this many sigmas from the scale is an outlier, not taught
    scale_min_travel_m: float = 3.0  # a fix teaches the scale only after this much driving
    scale_pass_m: float = 1.5  # a drive is judged by its end's pass of fixes, over this far past the last
    scale_bounds: tuple[float, float] = (0.85, 1.15)
    # A restarted brain resumes from the last saved estimate; the robot may have moved meanwhile.
    restart_position_m: float = 0.5
    restart_heading: float = math.radians(5.0)
    # Gyro bias learning: the base calibrates its gyro once, at start, and hides what the bias wanders
    # since behind its 1 deg/s dead band - except while it turns, when it adds it to the yaw.
    turn_hold_s: float = 0.5  # the base counts as turning until this long after its reading last moved
    bias_learn_rate: float = 0.3  # share of the bias a window of heading corrections shows, taken in
    bias_min_turn_s: float = 20.0  # a window of corrections teaches the bias only after this much turning
    bias_bound: float = math.radians(2.0)  # radians per second, either way


@dataclass(frozen=True, slots=True)
class Uncertainty:
    """1-sigma errors of the estimate and the distance driven since the last marker fix."""

    position_m: float
    heading: float  # radians
    since_fix_m: float

    def as_dict(self) -> dict[str, float]:
        """JSON-able form (heading in degrees) for the status snapshot."""
        return {
            "position_m": self.position_m,
            "heading_deg": math.degrees(self.heading),
            "since_fix_m": self.since_fix_m,
        }


@dataclass(frozen=True, slots=True)
class SavedPose:
    """An estimate as a brain persists it, so that a restarted brain starts from it, not from home.

    `base_yaw` and `base_odometer_m` are the base's counters (`Sensed.yaw`, `Sensed.odometer`) as
    they stand at `pose`: the last packet's, moved on by whatever the pose was moved on by (a pivot
    to its end, a drive to the watchdog). None: unknown (no packet yet, the seed form's odometer, a
    store written before they were kept). A restarted brain compares them with the first packet's.
    """

    pose: Pose
    position_m: float  # 1-sigma position error then, metres
    heading: float  # 1-sigma heading error then, radians
    base_yaw: float | None = None  # radians, the base's IMU reading at `pose` (SI; see `Sensed.yaw`)
    base_odometer_m: float | None = None  # metres, the base's wrapping odometer at `pose`

    def as_data(self) -> dict[str, float | None]:
        """The store record's fields."""
        p = self.pose
        return {"x": p.x, "y": p.y, "theta": p.theta, "position_m": self.position_m, "heading": self.heading,
                "base_yaw": self.base_yaw, "base_odometer_m": self.base_odometer_m}

    @classmethod
    def from_data(cls, data: Mapping[str, object]) -> SavedPose:
        """The inverse of `as_data`; ValueError naming the field that is missing or not a finite number.

        The base's counters may be missing or None (unknown)."""
        values = [_finite(name, data.get(name)) for name in ("x", "y", "theta", "position_m", "heading")]
        for name, value in zip(("position_m", "heading"), values[3:], strict=True):
            if value < 0:
                raise ValueError(f"saved pose field {name!r} must not be negative, got {value!r}")
        x, y, theta, position_m, heading = values
        yaw, odometer = (None if data.get(n) is None else _finite(n, data.get(n)) for n in _COUNTERS)
        return cls(Pose(x, y, wrap_angle(theta)), position_m, heading, yaw, odometer)


def _finite(name: str, value: object) -> float:
    """A saved pose field's value as a float; ValueError naming it if it is not a finite number."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"saved pose field {name!r} must be a finite number, got {value!r}")
    return float(value)


_COUNTERS = ("base_yaw", "base_odometer_m")  # SavedPose's optional fields


_READING_HEADING = math.radians(1.0)  # two IMU readings in whole degrees: each within half of one
_READING_M = 0.01  # two odometer readings in whole centimetres: each within half of one


class Localiser:
    """Pose estimate in the map frame: IMU turns, odometry distances, marker recalibration.

    Each packet's turn (radians, positive clockwise, so θ increases) turns θ; its distance
    advances the position along the heading midway through the turn (x += d·cos θ, y += d·sin θ).
    A distance the brain could only guess (packets lost on a seed-form line, filled from the speed
    it commanded) is passed as `guessed_m`: it moves the estimate and grows the position error
    by all of it, not by the per-metre drift. The start pose counts
    as an id-only fix made at `now` (default: the first update's time). The gyro bias the base's
    start-up calibration left (or that wandered since) shows only while it turns; heading corrections
    (measured marker yaws, wall matching) teach it and it is taken off each turning packet. It starts
    at 0, a restarted brain's too (the saved pose does not carry it).
    """

    def __init__(
        self, pose: Pose, config: LocaliserConfig | None = None, *, now: float | None = None
    ) -> None:
        self._config = config or LocaliserConfig()
        self._pose = Pose(pose.x, pose.y, wrap_angle(pose.theta))
        self._guessed_m = 0.0  # distance filled in by guess since the last fix, metres
        self._coast = _NO_COAST  # a gap's provisional drive (`coast`): dx, dy, metres
        self._sigma_fix_m = self._config.id_only_position_m
        self._sigma_fix_heading = self._config.id_only_heading
        self._since_fix_m = 0.0
        self._turned_since_fix = 0.0
        self._fix_time = now
        self._now = 0.0 if now is None else now
        self._scale = OdometryScale(self._config)
        self._driven = (0.0, 0.0)  # the odometry's displacement since the last fix, metres
        self._fixed_at = (self._pose.x, self._pose.y)  # the estimate the last fix left
        self._bias = 0.0  # the gyro's residual bias while the base turns, radians per second
        self._packet_at: float | None = None  # the last telemetry packet's time
        self._moved_at: float | None = None  # when the IMU reading last changed
        self._turning_s = 0.0  # turning time since the last bias learning step
        self._corrected = 0.0  # heading corrections since the last bias learning step, radians
        self._confirmed = True  # False from a resume until the first marker fix
        self._allowance = (0.0, 0.0)  # the restart allowances in the fix's sigmas (`resumed`, `reconcile`)

    @property
    def pose(self) -> Pose:
        """The current estimate."""
        return self._pose

    @property
    def uncertainty(self) -> Uncertainty:
        """The estimate's 1-sigma errors now."""
        c = self._config
        heading = (
            self._sigma_fix_heading
            + c.heading_per_rad * self._turned_since_fix
            + c.heading_per_s * (0.0 if self._fix_time is None else max(0.0, self._now - self._fix_time))
        )
        return Uncertainty(self.position_error_m, heading, self._since_fix_m)

    @property
    def position_error_m(self) -> float:
        """The estimate's 1-sigma position error now, metres (`uncertainty.position_m`, without the rest)."""
        drift = self._config.position_per_m * self._since_fix_m
        return self._sigma_fix_m + drift + self._guessed_m + self._coast[2]

    @property
    def confirmed(self) -> bool:
        """False from `resumed` until the first marker fix: the robot may have moved while unwatched."""
        return self._confirmed

    @property
    def odometry_scale(self) -> float:
        """True metres per metre the base reports, learnt from marker fixes (1.0 until then)."""
        return self._scale.scale

    @property
    def gyro_bias_dps(self) -> float:
        """The residual gyro bias learnt from heading corrections, degrees per second (0 until then)."""
        return math.degrees(self._bias)

    @classmethod
    def resumed(cls, saved: SavedPose, config: LocaliserConfig | None = None) -> Localiser:
        """A localiser starting from a saved estimate, its errors grown by the restart allowances."""
        localiser = cls(saved.pose, config)
        c = localiser._config
        localiser._sigma_fix_m = saved.position_m + c.restart_position_m
        localiser._sigma_fix_heading = saved.heading + c.restart_heading
        localiser._confirmed = False
        localiser._allowance = (c.restart_position_m, c.restart_heading)
        return localiser

    def reconcile(self, turn: float, distance_m: float | None) -> Pose:
        """A resumed estimate moved on by what the base did while no brain watched, as its counters tell.

        `turn` (radians, clockwise) and `distance_m` (metres as the base reports them; None: unknown,
        the saved pose's own guess stands) are measured since the saved pose, so each replaces the
        restart allowance it covers by the odometry's own error over it and the readings' whole
        degree or centimetre. The distance goes along the heading midway through the turn, as in
        `update`. Once per resume: the allowances, once replaced, are gone.
        """
        c = self._config
        position_allowance, heading_allowance = self._allowance
        distance = 0.0 if distance_m is None else distance_m * self._scale.scale
        mid = self._pose.theta + turn / 2.0
        self._pose = Pose(
            self._pose.x + distance * math.cos(mid),
            self._pose.y + distance * math.sin(mid),
            wrap_angle(self._pose.theta + turn),
        )
        self._sigma_fix_heading += c.heading_per_rad * abs(turn) + _READING_HEADING - heading_allowance
        if distance_m is not None:
            self._sigma_fix_m += c.position_per_m * abs(distance) + _READING_M - position_allowance
            position_allowance = 0.0
        self._allowance = (position_allowance, 0.0)
        self._fixed_at = (self._pose.x, self._pose.y)  # what the base did unseen is no drive to learn from
        return self._pose

    def saved(self) -> SavedPose:
        """The estimate and its errors now, to persist."""
        sigma = self.uncertainty
        return SavedPose(self._pose, sigma.position_m, sigma.heading)

    def update(self, turn: float, distance_m: float, now: float, *, guessed_m: float = 0.0) -> Pose:
        """Apply one telemetry packet's turn (radians, clockwise) and distance driven (metres).

        `guessed_m` is distance added by guess (see the class docstring), included in `distance_m`.
        While the base turns, the learnt gyro bias is taken off the packet's turn. A provisional drive
        (`coast`) is taken back first: the packet says what the base did.
        """
        if self._coast is not _NO_COAST:
            self._uncoast()
        turning_s = self._turning(turn, now)
        if turning_s:
            self._turning_s += turning_s
            turn -= self._bias * turning_s
        if guessed_m:
            self._guessed_m += abs(guessed_m) * self._scale.scale
        distance = distance_m * self._scale.scale
        pose = self._pose
        if distance or turn:  # else the robot stands (at a door, in the kitchen): nothing to move
            mid = pose.theta + turn / 2.0
            dx, dy = distance * math.cos(mid), distance * math.sin(mid)
            self._pose = pose = Pose(pose.x + dx, pose.y + dy, wrap_angle(pose.theta + turn))
            self._since_fix_m += abs(distance)
            if self._scale.judging and self._since_fix_m > self._config.scale_pass_m:
                self._scale.end_pass()
            ex, ey = self._driven
            self._driven = (ex + dx, ey + dy)
            self._turned_since_fix += abs(turn)
        if now > self._now:
            self._now = now
        if self._fix_time is None:
            self._fix_time = now
        return pose

    def coast(self, distance_m: float) -> Pose:
        """While telemetry is lost: the estimate `distance_m` (metres as the base reports them) ahead along
        its heading, provisionally - the brain's guess of how far the base drove on its own since the
        last packet, all of it counted in the position uncertainty. Each call replaces the last guess;
        the next `update` takes it back before applying what the packet reports (a checked packet
        brings the lost distance), a marker fix keeps the pose it sets.
        """
        self._uncoast()
        distance = distance_m * self._scale.scale
        p = self._pose
        dx, dy = distance * math.cos(p.theta), distance * math.sin(p.theta)
        self._pose = Pose(p.x + dx, p.y + dy, p.theta)
        self._coast = (dx, dy, abs(distance))
        return self._pose

    @property
    def coasted_m(self) -> float:
        """The provisional distance `coast` added since the last packet, metres (0 when none)."""
        return self._coast[2]

    def _uncoast(self) -> None:
        if self._coast is _NO_COAST:  # the common case: no gap since the last packet
            return
        dx, dy, _ = self._coast
        if dx or dy:
            p = self._pose
            self._pose = Pose(p.x - dx, p.y - dy, p.theta)
        self._coast = _NO_COAST

    def shift(self, dx: float, dy: float, dtheta: float = 0.0) -> Pose:
        """Move the estimate by (dx, dy) metres and turn it by `dtheta` (a wall-matching correction).

        A heading correction counts toward the gyro bias learning.
        """
        self._pose = Pose(self._pose.x + dx, self._pose.y + dy, wrap_angle(self._pose.theta + dtheta))
        self._learn_bias(dtheta)
        return self._pose

    def take_back(self, x: float, y: float) -> Pose:
        """Take the estimate back to (x, y): odometry the base counted while nothing moved (a stall).
        The distance leaves the drive's displacement too, so no scale lesson counts it as driven (it
        stays in the distance travelled, so the drive reads as bent and teaches little or nothing)."""
        pose = self._pose
        ex, ey = self._driven
        self._driven = (ex + x - pose.x, ey + y - pose.y)
        self._pose = Pose(x, y, pose.theta)
        return self._pose

    def recalibrate(
        self, detection: Detection, registry: Mapping[int, MarkerLike], now: float | None = None
    ) -> Recalibration:
        """Correct the pose from a marker detection; an unknown id changes nothing but is reported.

        Id only: the pose becomes the marker's calibrated pose (the seed's rule). Range and bearing
        (and yaw): the pose the sighting implies is weighed against the dead-reckoned one by their
        1-sigma errors (a scalar Kalman update, heading first, then position), so one noisy sighting
        cannot throw the estimate and a long drive without markers is corrected almost wholly.
        Raises ValueError (naming the field) for a detection whose measurements are not usable.
        """
        check_detection(detection)
        when = self._now if now is None else now
        before = self._pose
        marker = registry.get(detection.marker_id)
        if marker is None:
            return Recalibration(detection.marker_id, RecalKind.UNKNOWN_MARKER, before, before)
        c = self._config
        if detection.range_m is None:
            self._pose = marker.pose
            self._scale.fixed(self._leg(), (*self._fixed_at, self._sigma_fix_m), None)
            self._fix(c.id_only_position_m, c.id_only_heading, when)
            return Recalibration(detection.marker_id, RecalKind.ID_ONLY, before, self._pose)
        prior = self.uncertainty
        theta, sigma_heading = before.theta, prior.heading
        measured = sighted_heading(detection, marker)
        if measured is not None:
            gain = _gain(sigma_heading, c.measured_heading)
            theta = wrap_angle(theta + gain * wrap_angle(measured - theta))
            sigma_heading *= math.sqrt(1.0 - gain)
            self._learn_bias(wrap_angle(theta - before.theta))
        x, y = sighted_position(detection, marker, theta)
        gain = _gain(prior.position_m, c.measured_position_m + detection.range_m * sigma_heading)
        self._pose = after = Pose(before.x + gain * (x - before.x), before.y + gain * (y - before.y), theta)
        sigma = prior.position_m * math.sqrt(1.0 - gain)
        self._scale.fixed(self._leg(), (*self._fixed_at, self._sigma_fix_m), (after.x, after.y, sigma))
        self._fix(sigma, sigma_heading, when)
        return Recalibration(detection.marker_id, RecalKind.RANGE_BEARING, before, self._pose)

    def _turning(self, turn: float, now: float) -> float:
        """Seconds of this packet during which the base's rate was past its dead band, as far as it shows.

        The reading moves in whole degrees: a base steering at a few degrees per second changes it
        only every few packets, so the base counts as turning until `turn_hold_s` after a change.
        """
        previous = now if self._packet_at is None else self._packet_at
        self._packet_at = now
        if turn:
            self._moved_at = now
        hold = self._config.turn_hold_s
        if self._moved_at is None or now - self._moved_at >= hold:
            return 0.0
        return min(now - previous, hold)

    def _learn_bias(self, correction: float) -> None:
        """Heading corrections, per second turned since the last learning step, are bias left in the turns.

        The base adds its residual bias r to the yaw whenever it turns, so the corrections of a window
        sum to -(r - learnt) times its turning time; a share of that is taken into the learnt bias.
        """
        self._corrected += correction
        c = self._config
        if self._turning_s < c.bias_min_turn_s:
            return
        bias = self._bias - c.bias_learn_rate * self._corrected / self._turning_s
        self._bias = max(-c.bias_bound, min(c.bias_bound, bias))
        self._turning_s = 0.0
        self._corrected = 0.0

    def _leg(self) -> Leg:
        """The odometry since the last fix, for the scale's lessons (`rdbot.locate.scale`)."""
        ex, ey = self._driven
        travelled = self._since_fix_m
        bent = travelled - math.hypot(ex, ey)  # the part of the leg that was not straight
        return Leg(ex, ey, travelled, self._guessed_m, self.uncertainty.heading * bent)

    def _fix(self, position_m: float, heading: float, now: float) -> None:
        self._confirmed = True
        self._allowance = (0.0, 0.0)  # the sigmas are the fix's: no restart allowance left in them
        self._driven = (0.0, 0.0)
        self._fixed_at = (self._pose.x, self._pose.y)
        self._sigma_fix_m = position_m
        self._sigma_fix_heading = heading
        self._since_fix_m = 0.0
        self._guessed_m = 0.0
        self._coast = _NO_COAST
        self._turned_since_fix = 0.0
        self._fix_time = now
        self._now = max(self._now, now)


def _gain(prior: float, measured: float) -> float:
    """The weight of a measurement with 1-sigma error `measured` against an estimate with `prior`."""
    return prior**2 / (prior**2 + measured**2)
