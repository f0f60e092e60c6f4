"""Wall centering while going forward (SPEC §2): the firmware's rules, with a PID law on L-R between them.

The rules decide which law steers, from the two side distances:
- a wall closer than `wall_close_cm`: steer away from it, the inner wheel at `inner_pwm` there and
  slowing toward 0 as the wall comes closer (checked first: safety before the intersection rule);
- |L-R| > `intersection_cm`: an intersection or an opening (a missing echo reads as 200): go
  straight: the gyro's turn rate is damped out, and the robot steers away from a side that comes
  closer than it was when the rule took over (never toward the opening); both sides silent is the same;
- |L-R| <= `centered_cm`: centred, go straight (only the damping term acts);
- otherwise steer toward the larger side, proportionally to L-R, damped by its rate of change, with
  an integral term for the steady pull of mismatched wheels.

The law runs at the side sensors' rate (`centering_period_s`, 20 Hz) and its output, the steering
differential in PWM, is held between updates. Except near a wall, authority is bounded by the
firmware's inner-wheel figure: at cruise the inner wheel never drops below `inner_pwm`.
"""

from __future__ import annotations

import enum

from rdbot.base.config import BaseConfig


class CenteringRule(enum.Enum):
    """Which of SPEC §2's centering rules applies to a pair of side distances."""

    WALL_LEFT = "wall_left"  # too close on the left: steer right
    WALL_RIGHT = "wall_right"  # too close on the right: steer left
    INTERSECTION = "intersection"
    CENTRED = "centred"
    TRACKING = "tracking"  # steer toward the larger side


def centering_rule(left_cm: int, right_cm: int, config: BaseConfig) -> CenteringRule:
    """The rule for these side distances (whole cm, already clamped to the sensor maximum)."""
    if min(left_cm, right_cm) < config.wall_close_cm and left_cm != right_cm:
        return CenteringRule.WALL_LEFT if left_cm < right_cm else CenteringRule.WALL_RIGHT
    gap = abs(left_cm - right_cm)
    if gap > config.intersection_cm:
        return CenteringRule.INTERSECTION
    if gap <= config.centered_cm:
        return CenteringRule.CENTRED
    return CenteringRule.TRACKING


class _Signal(enum.Enum):
    GAP = "gap"  # both walls in sight: L-R
    HOLD = "hold"  # an intersection or no wall: no turning (gyro), and no nearer to either wall


class WallCentering:
    """The steering law, sans-I/O: `update` gives the steering differential, positive = turn left.

    With both walls in sight it is a PID on L-R. At an intersection it opposes any turn the gyro
    measures, and steers away from a side that comes closer than it was when the rule took over
    (counted twice, in L-R units: 1 cm sideways changes L-R by 2 cm), never toward an opening. The
    integral term, which learns the steady pull of mismatched wheels, is shared by both.
    """

    __slots__ = ("_cfg", "_next_t", "_last_t", "_signal", "_error", "_rate", "_sides", "_steer",
                 "_integral", "rule")

    def __init__(self, config: BaseConfig) -> None:
        self._cfg = config
        self.rule = CenteringRule.CENTRED
        self.reset()

    def reset(self) -> None:
        """Forget the past (a new FWD command): the next `update` computes afresh."""
        self._next_t = self._last_t = float("-inf")
        self._signal: _Signal | None = None
        self._error = 0.0  # at the previous update, L-R units
        self._rate = 0.0  # smoothed d(error)/dt, cm/s
        self._sides = (0, 0)  # L and R (cm) when the intersection began
        self._steer = 0
        self._integral = 0.0  # PWM: learns the steady pull of mismatched wheels, kept across rules

    def update(self, now: float, left_cm: int, right_cm: int, turn_dps: float, speed_pwm: int) -> int:
        """Steering differential in PWM for a forward speed `speed_pwm`: the inner wheel runs this much
        slower (positive: the left wheel, turning left). `turn_dps` is the gyro's rate, clockwise > 0."""
        cfg = self._cfg
        if now < self._next_t:
            return self._steer
        self._next_t = now + cfg.centering_period_s - 1e-9
        inner = round(speed_pwm * cfg.inner_pwm / cfg.cruise_pwm)
        authority = speed_pwm - inner
        rule = self.rule = centering_rule(left_cm, right_cm, cfg)
        if rule is CenteringRule.WALL_LEFT or rule is CenteringRule.WALL_RIGHT:
            # the inner wheel slows from `inner` at wall_close_cm to 0 at contact: a sharper turn the
            # closer the wall, so a robot pointed at it turns away before it scrapes
            gap = min(left_cm, right_cm) / cfg.wall_close_cm
            away = speed_pwm - round(inner * gap)
            self._steer = -away if rule is CenteringRule.WALL_LEFT else away
            return self._steer
        proportional, damping = self._pd(now, rule, left_cm, right_cm, turn_dps)
        steer = proportional + self._integral + damping
        if abs(steer) < authority:  # integrate only while unsaturated: no wind-up after a pivot
            limit = cfg.integral_share * authority
            self._integral += proportional * cfg.centering_period_s / cfg.integral_time_s
            self._integral = max(-limit, min(limit, self._integral))
        self._steer = max(-authority, min(authority, round(steer)))
        return self._steer

    def _pd(self, now: float, rule: CenteringRule, left_cm: int, right_cm: int,
            turn_dps: float) -> tuple[float, float]:
        """The proportional and damping terms, PWM, of the signal the rule selects."""
        cfg = self._cfg
        blind = cfg.sensor_max_cm
        if rule is CenteringRule.INTERSECTION or (left_cm >= blind and right_cm >= blind):
            if self._signal is not _Signal.HOLD:
                self._signal, self._sides = _Signal.HOLD, (left_cm, right_cm)
            left_0, right_0 = self._sides
            closer = 2.0 * (min(0, left_cm - left_0) - min(0, right_cm - right_0))  # < 0: push right
            # turning clockwise: steer left; integrated, this term also holds the heading, slowly
            return cfg.turn_damping * turn_dps + cfg.centering_kp * closer, 0.0
        error = float(left_cm - right_cm)
        if self._signal is _Signal.GAP:
            raw = (error - self._error) / (now - self._last_t)
            self._rate += cfg.rate_smoothing * (raw - self._rate)
        self._signal, self._error, self._last_t = _Signal.GAP, error, now
        proportional = 0.0 if rule is CenteringRule.CENTRED else cfg.centering_kp * error
        return proportional, cfg.centering_kd * self._rate
