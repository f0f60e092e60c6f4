"""Motion: the ramp profile, reversing through 0, immediate STOP, wall centering and pivots by angle."""

from __future__ import annotations

import pytest

from rdbot.base import BaseConfig, BaseMode, CenteringRule, WallCentering, centering_rule
from rdbot.protocol import Action

CFG = BaseConfig()


def changes(rig, ms: int) -> list[tuple[int, int, int]]:
    """Tick for `ms` and list (ms since start, left PWM, right PWM) at each change of the wheels."""
    start, seen, last = rig.ms, [], None
    for _ in range(ms // rig.step_ms):
        rig.tick()
        if rig.wheels != last:
            last = rig.wheels
            seen.append((rig.ms - rig.step_ms - start, *last))
    return seen


def test_fwd_ramps_6_pwm_every_12_ms_up_to_cruise(rig):
    rig.send(Action.FWD, 0)
    profile = changes(rig, 600)
    assert profile == [(12 * n, 6 * (n + 1), 6 * (n + 1)) for n in range(30)]
    assert rig.wheels == (180, 180)


def test_ramp_keeps_its_rate_when_ticks_are_coarser_than_12_ms(make_rig):
    rig = make_rig(step_ms=10)
    rig.calibrate()
    rig.send(Action.FWD, 120)
    profile = changes(rig, 400)
    # steps due at 0, 12, 24, ... ms are applied at the first tick at or after them
    expected, pwm = [], 0
    for t in range(0, 400, 10):
        due = sum(1 for n in range(20) if 12 * n <= t)
        if min(6 * due, 120) != pwm:
            pwm = min(6 * due, 120)
            expected.append((t, pwm, pwm))
    assert profile == expected
    assert rig.wheels == (120, 120)


def test_fwd_argument_sets_the_target_pwm(rig):
    rig.send(Action.FWD, 100)
    profile = changes(rig, 400)
    assert [p[1] for p in profile] == [6 * n for n in range(1, 17)] + [100]


def test_reversing_ramps_each_wheel_to_zero_before_turning_backwards(rig):
    rig.send(Action.FWD, 130)
    rig.run(500)
    assert rig.wheels == (130, 130)
    rig.send(Action.BACK, 130)
    lefts = [p[1] for p in changes(rig, 1000)]
    assert lefts[:22] == [124 - 6 * n for n in range(21)] + [0]  # 130 → 4 → 0, never jumping past 0
    assert lefts[22:] == [-6 * n for n in range(1, 22)] + [-130]
    assert rig.outputs.left.forward is False and rig.outputs.left.pwm == 130


def test_stop_is_immediate_with_brakes(rig):
    rig.send(Action.FWD)
    rig.run(500)
    rig.send(Action.STOP)
    out = rig.tick()
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    assert out.left.brake and out.right.brake
    assert rig.controller.mode is BaseMode.STOPPED


def test_centering_rules_pure():
    assert centering_rule(80, 60, CFG) is CenteringRule.TRACKING  # steer toward the larger side
    assert centering_rule(72, 68, CFG) is CenteringRule.CENTRED  # |L-R| <= 4
    assert centering_rule(68, 73, CFG) is CenteringRule.TRACKING
    assert centering_rule(40, 91, CFG) is CenteringRule.INTERSECTION  # |L-R| > 50
    assert centering_rule(40, 90, CFG) is CenteringRule.TRACKING
    assert centering_rule(14, 60, CFG) is CenteringRule.WALL_LEFT  # close wall: steer away
    assert centering_rule(60, 14, CFG) is CenteringRule.WALL_RIGHT
    assert centering_rule(10, 200, CFG) is CenteringRule.WALL_LEFT  # a close wall wins over the intersection
    assert centering_rule(12, 12, CFG) is CenteringRule.CENTRED
    assert centering_rule(200, 200, CFG) is CenteringRule.CENTRED


def test_centering_steers_toward_the_larger_side_within_the_inner_wheel_bound(rig):
    rig.set(left_cm=90, right_cm=60)
    rig.send(Action.FWD)
    rig.run(600)
    left, right = rig.wheels
    assert right == 180 and 130 <= left < 180  # turning left: the left wheel is inside
    rig.set(left_cm=60, right_cm=90)
    rig.run(600)
    left, right = rig.wheels
    assert left == 180 and 130 <= right < 180


def steering(gaps: list[int], period_us: int = 50_000) -> list[int]:
    """The steering differential after each update, for L-R taking these values (corridor 140 cm)."""
    law = WallCentering(CFG)
    return [law.update(i * period_us, 70 + g // 2, 70 - g + g // 2, 0, 180) for i, g in enumerate(gaps)]


def test_steering_grows_with_the_gap():
    assert 0 < steering([10] * 5)[-1] < steering([20] * 5)[-1] < steering([40] * 5)[-1]
    assert steering([-20] * 5)[-1] == -steering([20] * 5)[-1]


def test_steering_is_damped_when_the_robot_already_closes_the_gap():
    closing = steering(list(range(40, 29, -1)))
    static = steering([30] * 11)
    assert closing[-1] < static[-1]


def test_steering_learns_a_steady_pull_but_stays_within_authority():
    held = steering([20] * 400)
    assert held[40] > held[1]  # the integral term adds up while the gap persists
    assert max(held) <= 50  # 180 - 130 at cruise


def test_centering_goes_straight_when_centred(rig):
    rig.set(left_cm=82, right_cm=78)
    rig.send(Action.FWD)
    rig.run(600)
    assert rig.wheels == (180, 180)


def test_at_an_intersection_it_goes_straight_and_never_toward_the_opening(rig):
    rig.set(left_cm=30, right_cm=150)
    rig.send(Action.FWD)
    rig.run(600)
    assert rig.wheels == (180, 180)
    assert rig.controller.centering_rule is CenteringRule.INTERSECTION
    rig.set(left_cm=60, right_cm=200)  # both sides recede: still straight
    rig.run(300)
    assert rig.wheels == (180, 180)


def test_at_an_intersection_it_steers_away_from_a_side_that_comes_closer(rig):
    rig.set(left_cm=30, right_cm=150)
    rig.send(Action.FWD)
    rig.run(600)
    rig.set(left_cm=24)
    rig.run(200)
    assert rig.wheels[0] == 180 > rig.wheels[1]  # drifting toward the left wall: steer right


def test_with_no_wall_in_sight_it_holds_its_heading(rig):
    rig.set(left_cm=200, right_cm=200)
    rig.send(Action.FWD)
    rig.run(600)
    assert rig.wheels == (180, 180)
    rig.set(gyro_z_raw=131 * 20)  # turning clockwise at 20 °/s
    rig.run(300)
    assert rig.wheels[0] < 180 == rig.wheels[1]  # steer back left


@pytest.mark.parametrize(("left_cm", "inner"), [(14, 121), (12, 104), (9, 78), (6, 52)])
def test_a_close_wall_is_steered_away_from_ever_more_sharply(rig, left_cm, inner):
    rig.set(left_cm=left_cm, right_cm=120)
    rig.send(Action.FWD)
    rig.run(600)
    # steering right, away from the left wall: 130 at 15 cm, toward 0 at contact (the side stop halts under 6)
    assert rig.wheels == (180, inner)


def test_inner_wheel_bound_scales_with_a_slower_target(rig):
    rig.set(left_cm=90, right_cm=40)
    rig.send(Action.FWD, 90)
    rig.run(3000)
    assert rig.wheels == (65, 90)  # 90 × 130/180


def test_back_does_not_center(rig):
    rig.set(left_cm=90, right_cm=60)
    rig.send(Action.BACK)
    rig.run(600)
    assert rig.wheels == (-180, -180)


def pivot(rig, action: Action, degrees: int, rate_dps: float, ms: int) -> list[tuple[int, float]]:
    """Pivot with the gyro reporting `rate_dps` whenever the wheels turn; returns (ms, yaw) while moving."""
    rig.send(action, degrees)
    trace = []
    for _ in range(ms):
        left, right = rig.wheels
        turning = left != 0 or right != 0
        rig.set(gyro_z_raw=round(rate_dps * 131) if turning else 0)
        rig.tick()
        if turning:
            trace.append((rig.ms, rig.controller.yaw_deg))
    return trace


def test_right_pivots_clockwise_and_stops_at_the_angle(rig):
    trace = pivot(rig, Action.RIGHT, 90, 100.0, 3000)
    assert rig.wheels == (0, 0)
    assert rig.controller.mode is BaseMode.STOPPED
    # it stopped in the very tick the integrated yaw reached 90°
    assert trace[-1][1] >= 90 > trace[-2][1]
    assert rig.controller.yaw_deg < 90.2


def test_left_pivots_counter_clockwise_by_the_angle(rig):
    start = rig.ms
    trace = pivot(rig, Action.LEFT, 45, -100.0, 3000)
    first = next(out for ms, out in rig.history if ms == start)
    assert (first.left.signed_pwm, first.right.signed_pwm) == (-6, 6)  # left wheel back, right forward
    assert trace[-1][1] <= -45 < trace[-2][1]
    assert rig.wheels == (0, 0)


def test_pivot_zero_turns_until_the_next_command(rig):
    pivot(rig, Action.RIGHT, 0, 100.0, 2000)
    assert rig.controller.mode is BaseMode.PIVOT_RIGHT
    assert rig.controller.yaw_deg > 150
    assert rig.wheels == (180, -180)
    rig.send(Action.STOP)
    rig.tick()
    assert rig.wheels == (0, 0)


def test_a_negative_or_huge_pivot_angle_is_ignored(rig):
    rig.send(Action.RIGHT, -90)
    rig.send(Action.LEFT, 100_000)
    rig.run(100)
    assert rig.wheels == (0, 0)
    assert rig.controller.stats.bad_arguments == 2
