"""Gyro bias learning: the bias the base adds to every turn is learnt from heading fixes and taken off."""

import dataclasses
import math

import pytest
from wire_feed import feed

from rdbot.geometry import Detection, Pose, wrap_angle
from rdbot.locate import Localiser, LocaliserConfig

PACKET_S = 0.05  # the base's telemetry period
EXACT = LocaliserConfig(measured_position_m=1e-9, measured_heading=1e-9)  # a marker fix is taken whole
NOT_LEARNING = dataclasses.replace(EXACT, bias_learn_rate=0.0)


@dataclasses.dataclass(frozen=True, slots=True)
class _Marker:
    x: float
    y: float
    facing: float
    pose: Pose


MARKER = _Marker(5.0, 2.0, math.pi / 2, Pose(5.0, 3.0, -math.pi / 2))
STAND = (4.0, 4.0)  # the robot pivots on this spot


class _Base:
    """The base's yaw as SPEC §2 has it: the gyro's rate past a 1 °/s dead band, in whole degrees.

    Its start-up calibration missed `bias_dps`: the dead band hides it standing still, a turn carries it.
    """

    def __init__(self, bias_dps: float) -> None:
        self.bias_dps = bias_dps
        self.yaw = 0.0

    def reading(self, rate_dps: float) -> int:
        rate = rate_dps + self.bias_dps
        if abs(rate) >= 1.0:
            self.yaw += rate * PACKET_S
        return math.floor(self.yaw + 0.5)


def _rate_dps(t: float) -> float:
    """Pivots back and forth: 3 s at 30 °/s clockwise, 2 s still, 3 s back, 2 s still."""
    phase = t % 10.0
    return 30.0 if phase < 3.0 else -30.0 if 5.0 <= phase < 8.0 else 0.0


def _fix(loc: Localiser, kind: str, truth: float, now: float) -> None:
    """An exact heading fix: a marker sighting with its yaw, or a wall match's heading correction."""
    if kind == "walls":
        loc.shift(0.0, 0.0, wrap_angle(truth - loc.pose.theta))
        return
    sight = math.atan2(MARKER.y - STAND[1], MARKER.x - STAND[0])
    seen = Detection(7, math.hypot(MARKER.x - STAND[0], MARKER.y - STAND[1]), sight - truth,
                     MARKER.facing - math.pi - truth)
    loc.recalibrate(seen, {7: MARKER}, now)


@dataclasses.dataclass(frozen=True, slots=True)
class _Run:
    loc: Localiser
    base: _Base
    worst: float  # the largest heading error over the run's second half, radians


def _pivot(config: LocaliserConfig, bias_dps: float, kind: str, minutes: float = 10.0) -> _Run:
    """Pivot for `minutes` with an exact heading fix every 20 s."""
    loc = Localiser(Pose(*STAND, 0.0), config, now=0.0)
    base = _Base(bias_dps)
    truth, worst = 0.0, 0.0
    packets = round(minutes * 60.0 / PACKET_S)
    for i in range(packets + 1):
        now = i * PACKET_S
        rate = _rate_dps(now)
        truth += math.radians(rate) * PACKET_S
        feed(loc, base.reading(rate), 0, now)
        if i >= packets // 2:
            worst = max(worst, abs(wrap_angle(loc.pose.theta - truth)))
        if i and i % 400 == 0:
            _fix(loc, kind, truth, now)
    return _Run(loc, base, worst)


@pytest.mark.parametrize("kind", ["marker", "walls"])
def test_a_residual_gyro_bias_is_learnt_and_the_heading_holds_between_fixes(kind):
    learning, fixed_only = _pivot(EXACT, 0.5, kind), _pivot(NOT_LEARNING, 0.5, kind)
    assert 0.35 < learning.loc.gyro_bias_dps < 0.6
    assert math.degrees(fixed_only.worst) > 5.0, "without learning, 20 s of pivots drift about 6 degrees"
    assert learning.worst < 0.2 * fixed_only.worst


@pytest.mark.parametrize("bias_dps", [0.5, -0.5])
def test_a_bias_of_either_sign_is_learnt(bias_dps):
    learnt = _pivot(EXACT, bias_dps, "marker").loc.gyro_bias_dps
    assert abs(learnt - bias_dps) < 0.15


def test_without_a_bias_the_estimate_stays_near_zero_and_nothing_gets_worse():
    learning, fixed_only = _pivot(EXACT, 0.0, "walls"), _pivot(NOT_LEARNING, 0.0, "walls")
    assert abs(learning.loc.gyro_bias_dps) < 0.05
    assert learning.worst <= fixed_only.worst + math.radians(0.5)


def test_the_learnt_bias_is_bounded():
    learnt = _pivot(EXACT, 5.0, "walls").loc.gyro_bias_dps  # far beyond what a start-up calibration leaves
    assert learnt == pytest.approx(math.degrees(EXACT.bias_bound))


def test_standing_still_the_learnt_bias_turns_nothing():
    run = _pivot(EXACT, 0.5, "walls", minutes=3.0)
    assert run.loc.gyro_bias_dps > 0.3
    reading = run.base.reading(0.0)  # standing, the dead band hides the bias: the reading stays

    def stand(seconds: float, since: float) -> float:
        for i in range(1, round(seconds / PACKET_S) + 1):
            feed(run.loc, reading, 0, since + i * PACKET_S)
        return run.loc.pose.theta

    heading = stand(1.0, 180.0)  # the base counts as turning for half a second after its last move
    assert stand(60.0, 181.0) == heading
