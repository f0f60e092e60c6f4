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
from rdbot.base.fixed import Fixed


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


def inner_pwm(speed_pwm: int, config: BaseConfig) -> int:
    """The inner wheel's share of `speed_pwm` when steering: speed × inner / cruise, halves rounded up."""
    return (2 * speed_pwm * config.inner_pwm + config.cruise_pwm) // (2 * config.cruise_pwm)


class WallCentering:
    """The steering law, sans-I/O: `update` gives the steering differential, positive = turn left.

    With both walls in sight it is a PID on L-R. At an intersection it opposes any turn the gyro
    measures, and steers away from a side that comes closer than it was when the rule took over
    (counted twice, in L-R units: 1 cm sideways changes L-R by 2 cm), never toward an opening. The
    integral term, which learns the steady pull of mismatched wheels, is shared by both.

    It computes as the firmware does (firmware/base/core/centering.cpp): the terms in thousandths of
    a PWM step, the rate of L-R in thousandths of cm/s, every division rounding down.
    """

    __slots__ = ("_cfg", "_fx", "_next_us", "_last_us", "_signal", "_error", "_rate_m", "_sides", "_steer",
                 "_integral_m", "rule")

    def __init__(self, config: BaseConfig, fixed: Fixed | None = None) -> None:
        self._cfg = config
        self._fx = fixed or Fixed.of(config)
        self.rule = CenteringRule.CENTRED
        self.reset()

    def reset(self) -> None:
        """Forget the past (a new FWD command): the next `update` computes afresh."""
        self._next_us: int | None = None
        self._last_us = 0
        self._signal: _Signal | None = None
        self._error = 0  # L-R at the previous update, cm
        self._rate_m = 0  # smoothed d(error)/dt, thousandths of cm/s
        self._sides = (0, 0)  # L and R (cm) when the intersection began
        self._steer = 0
        self._integral_m = 0  # milli-PWM: learns the steady pull of mismatched wheels, kept across rules

    @property
    def next_update_us(self) -> int | None:
        """When the law next computes afresh, whole µs (None: at the next `update`)."""
        return self._next_us

    def update(self, now_us: int, left_cm: int, right_cm: int, turn: int, speed_pwm: int) -> int:
        """Steering differential in PWM for a forward speed `speed_pwm`: the inner wheel runs this much
        slower (positive: the left wheel, turning left). `now_us` is the time in whole µs; `turn` the
        gyro's dead-banded rate in `Fixed.gyro_dps` units (one °/s), clockwise > 0."""
        cfg, fx = self._cfg, self._fx
        if self._next_us is not None and now_us < self._next_us:
            return self._steer
        self._next_us = now_us + fx.centering_period_us
        inner = inner_pwm(speed_pwm, cfg)
        authority = speed_pwm - inner
        rule = self.rule = centering_rule(left_cm, right_cm, cfg)
        if rule is CenteringRule.WALL_LEFT or rule is CenteringRule.WALL_RIGHT:
            # the inner wheel slows from `inner` at wall_close_cm to 0 at contact: a sharper turn the
            # closer the wall, so a robot pointed at it turns away before it scrapes
            nearest = min(left_cm, right_cm)
            away = speed_pwm - (2 * inner * nearest + cfg.wall_close_cm) // (2 * cfg.wall_close_cm)
            self._steer = -away if rule is CenteringRule.WALL_LEFT else away
            return self._steer
        proportional, damping = self._pd(now_us, rule, left_cm, right_cm, turn)
        steer_m = proportional + self._integral_m + damping
        if abs(steer_m) < authority * 1000:  # integrate only while unsaturated: no wind-up after a pivot
            limit = fx.integral_share_m * authority
            self._integral_m += proportional * fx.centering_period_us // fx.integral_time_us
            self._integral_m = max(-limit, min(limit, self._integral_m))
        self._steer = max(-authority, min(authority, (steer_m + 500) // 1000))
        return self._steer

    def _pd(self, now_us: int, rule: CenteringRule, left_cm: int, right_cm: int,
            turn: int) -> tuple[int, int]:
        """The proportional and damping terms, milli-PWM, of the signal the rule selects."""
        cfg, fx = self._cfg, self._fx
        blind = cfg.sensor_max_cm
        if rule is CenteringRule.INTERSECTION or (left_cm >= blind and right_cm >= blind):
            if self._signal is not _Signal.HOLD:
                self._signal, self._sides = _Signal.HOLD, (left_cm, right_cm)
            left_0, right_0 = self._sides
            closer = 2 * (min(0, left_cm - left_0) - min(0, right_cm - right_0))  # < 0: push right
            # turning clockwise: steer left; integrated, this term also holds the heading, slowly
            return fx.turn_damping_m * turn // fx.gyro_dps + fx.centering_kp_m * closer, 0
        error = left_cm - right_cm
        if self._signal is _Signal.GAP:
            raw_m = (error - self._error) * 1_000_000_000 // (now_us - self._last_us)
            self._rate_m += fx.rate_smoothing_m * (raw_m - self._rate_m) // 1000
        self._signal, self._error, self._last_us = _Signal.GAP, error, now_us
        proportional = 0 if rule is CenteringRule.CENTRED else fx.centering_kp_m * error
        return proportional, fx.centering_kd_m * self._rate_m // 1000
