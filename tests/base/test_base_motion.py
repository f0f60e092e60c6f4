"""Motion: the ramp profile, reversing through 0, immediate STOP, wall centering and pivots by angle."""

from __future__ import annotations

from rdbot.base import BaseConfig, BaseMode, Steer, steer_for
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


def test_steer_rules_pure():
    assert steer_for(80, 60, CFG) is Steer.LEFT  # toward the larger side
    assert steer_for(60, 80, CFG) is Steer.RIGHT
    assert steer_for(72, 68, CFG) is Steer.STRAIGHT  # |L-R| <= 4: centred
    assert steer_for(68, 73, CFG) is Steer.RIGHT
    assert steer_for(40, 91, CFG) is Steer.STRAIGHT  # |L-R| > 50: intersection
    assert steer_for(40, 90, CFG) is Steer.RIGHT
    assert steer_for(14, 60, CFG) is Steer.RIGHT  # close wall: steer away
    assert steer_for(60, 14, CFG) is Steer.LEFT
    assert steer_for(10, 200, CFG) is Steer.RIGHT  # a close wall wins over the intersection rule
    assert steer_for(200, 10, CFG) is Steer.LEFT
    assert steer_for(12, 12, CFG) is Steer.STRAIGHT


def test_centering_slows_the_inner_wheel_toward_the_larger_side(rig):
    rig.set(left_cm=90, right_cm=60)
    rig.send(Action.FWD)
    rig.run(600)
    assert rig.wheels == (130, 180)  # steering left: left wheel inside
    rig.set(left_cm=60, right_cm=90)
    rig.run(600)
    assert rig.wheels == (180, 130)


def test_centering_goes_straight_at_an_intersection_and_when_centred(rig):
    rig.set(left_cm=30, right_cm=150)
    rig.send(Action.FWD)
    rig.run(600)
    assert rig.wheels == (180, 180)
    rig.set(left_cm=82, right_cm=78)
    rig.run(600)
    assert rig.wheels == (180, 180)


def test_centering_steers_away_from_a_close_wall(rig):
    rig.set(left_cm=12, right_cm=120)
    rig.send(Action.FWD)
    rig.run(600)
    assert rig.wheels == (180, 130)  # steering right, away from the left wall


def test_inner_wheel_scales_with_a_slower_target(rig):
    rig.set(left_cm=90, right_cm=60)
    rig.send(Action.FWD, 90)
    rig.run(600)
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
