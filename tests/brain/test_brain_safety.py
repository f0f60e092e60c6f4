"""Obstacle behaviour: wait 5 s, evade toward the freer side with a 90° pivot, hold after repeated failure."""

import math

import pytest

from rdbot.brain.config import BrainConfig
from rdbot.brain.events import NavEvent
from rdbot.brain.safety import GuardPhase, ObstacleGuard, Ranges
from rdbot.protocol import Action, Command

CONFIG = BrainConfig()
BLOCKED_LEFT_FREE = Ranges(left=1.5, right=0.4, front=0.15, back=2.0)
BLOCKED_RIGHT_FREE = Ranges(left=0.4, right=1.5, front=0.15, back=2.0)
OPEN = Ranges(left=1.0, right=1.0, front=2.0, back=2.0)


def _run(guard, ranges, heading, start, end, to_goal=10.0):
    """Step the guard every 0.2 s over [start, end); returns the (time, step) pairs."""
    steps = []
    t = start
    while t < end - 1e-9:
        steps.append((t, guard.step(ranges, heading, to_goal, t)))
        t = round(t + 0.2, 6)
    return steps


def _events(steps):
    return [n.event for _, s in steps for n in s.notices]


def test_obstacle_waits_five_seconds_without_moving():
    guard = ObstacleGuard(CONFIG)
    notices = guard.trigger(BLOCKED_LEFT_FREE, 0.0)
    assert [n.event for n in notices] == [NavEvent.OBSTACLE]
    steps = _run(guard, BLOCKED_LEFT_FREE, 0.0, 0.0, 5.0)
    assert {s.command.action for _, s in steps} == {Action.HEARTBEAT}
    assert guard.phase is GuardPhase.WAITING


def test_still_blocked_after_the_wait_pivots_90_toward_the_freer_side():
    for ranges, action in ((BLOCKED_LEFT_FREE, Action.LEFT), (BLOCKED_RIGHT_FREE, Action.RIGHT)):
        guard = ObstacleGuard(CONFIG)
        guard.trigger(ranges, 0.0)
        _run(guard, ranges, 0.0, 0.0, 5.0)
        step = guard.step(ranges, 0.0, 10.0, 5.0)
        assert step.command == Command(action, 90)
        assert [n.event for n in step.notices] == [NavEvent.EVADING]


def test_evasion_advances_after_the_pivot_then_hands_back_for_a_replan():
    guard = ObstacleGuard(CONFIG)
    guard.trigger(BLOCKED_LEFT_FREE, 0.0)
    _run(guard, BLOCKED_LEFT_FREE, 0.0, 0.0, 5.2)  # the pivot LEFT 90 went out at 5.0
    assert guard.phase is GuardPhase.PIVOTING
    assert guard.step(OPEN, -math.radians(30), 10.0, 5.4).command.action is Action.HEARTBEAT  # still turning
    step = guard.step(OPEN, -math.radians(88), 10.0, 5.6)  # turned counter-clockwise: θ decreased
    assert step.command == Command(Action.FWD, 0)
    advance = _run(guard, OPEN, -math.radians(88), 5.8, 7.0)
    assert [s.command for _, s in advance if s.command] == [Command(Action.FWD, 0)] * 4
    assert _events(advance) == [NavEvent.EVADED]
    assert guard.phase is GuardPhase.CLEAR


def test_advance_stops_as_soon_as_the_front_closes_in():
    guard = ObstacleGuard(CONFIG)
    guard.trigger(BLOCKED_RIGHT_FREE, 0.0)
    _run(guard, BLOCKED_RIGHT_FREE, 0.0, 0.0, 5.2)
    guard.step(OPEN, math.radians(90), 10.0, 5.2)
    step = guard.step(Ranges(1.0, 1.0, 0.25, 2.0), math.radians(90), 10.0, 5.4)
    assert step.command is None
    assert [n.event for n in step.notices] == [NavEvent.EVADED]


def test_an_obstacle_that_moves_away_during_the_wait_lets_the_robot_drive_on():
    guard = ObstacleGuard(CONFIG)
    guard.trigger(BLOCKED_LEFT_FREE, 0.0)
    _run(guard, BLOCKED_LEFT_FREE, 0.0, 0.0, 2.0)
    steps = _run(guard, OPEN, 0.0, 2.0, 3.0)
    assert _events(steps) == [NavEvent.CLEARED]
    assert all(s.command is None or s.command.action is Action.HEARTBEAT for _, s in steps)
    assert guard.phase is GuardPhase.CLEAR


def test_a_side_stop_with_the_front_clear_is_no_clear_way_it_evades_away_from_that_side():
    # the base stopped for a wall 4 cm on its left (its side stop) and refuses FWD until it clears:
    # driving on would be refused for ever; after the wait it pivots away from the wall
    grazing = Ranges(left=0.04, right=1.2, front=2.0, back=2.0)
    guard = ObstacleGuard(CONFIG)
    notices = guard.trigger(grazing, 0.0)
    assert notices[0].detail == "obstacle 0.04 m on the left: stopped, waiting"
    steps = _run(guard, grazing, 0.0, 0.0, 5.0)
    assert NavEvent.CLEARED not in _events(steps)
    step = guard.step(grazing, 0.0, 10.0, 5.0)
    assert step.command == Command(Action.RIGHT, 90)


def _evade_once(guard, start, to_goal):
    guard.trigger(BLOCKED_LEFT_FREE, start)
    steps = _run(guard, BLOCKED_LEFT_FREE, 0.0, start, start + 5.2, to_goal)
    if guard.phase is GuardPhase.PIVOTING:
        steps += _run(guard, OPEN, -math.pi / 2, start + 5.2, start + 7.0, to_goal)
    return steps


def test_three_evasions_without_progress_hold_and_resume_when_the_way_clears():
    guard = ObstacleGuard(CONFIG)
    for i in range(3):
        assert NavEvent.EVADING in _events(_evade_once(guard, 10.0 * i, 10.0))
    steps = _evade_once(guard, 30.0, 10.0)
    assert NavEvent.HOLDING in _events(steps)
    assert guard.phase is GuardPhase.HOLDING
    commands = {s.command.action for _, s in steps if s.command}
    assert Action.FWD not in commands and Action.LEFT not in commands
    held = _run(guard, OPEN, 0.0, 35.2, 45.0)  # clear, but a hold lasts at least 10 s
    assert _events(held) == []
    assert {s.command.action for _, s in held} == {Action.HEARTBEAT}
    assert _events(_run(guard, OPEN, 0.0, 45.0, 46.0)) == [NavEvent.RESUMED]


def test_evasions_that_make_progress_never_hold():
    guard = ObstacleGuard(CONFIG)
    for i in range(6):
        events = _events(_evade_once(guard, 10.0 * i, 30.0 - 2.0 * i))
        assert NavEvent.EVADING in events and NavEvent.HOLDING not in events


def test_evasions_spread_over_more_than_a_minute_never_hold():
    guard = ObstacleGuard(CONFIG)
    for i in range(5):
        assert NavEvent.HOLDING not in _events(_evade_once(guard, 31.0 * i, 10.0))


def test_a_clear_spell_from_before_the_obstacle_does_not_count():
    guard = ObstacleGuard(CONFIG)
    _evade_once(guard, 0.0, 10.0)
    _run(guard, OPEN, 0.0, 7.0, 20.0)  # long clear, guard idle
    guard.trigger(BLOCKED_LEFT_FREE, 20.0)
    steps = _run(guard, OPEN, 0.0, 20.2, 20.6)  # the obstacle left at once, but not clear_s ago yet
    assert _events(steps) == []
    assert _events(_run(guard, OPEN, 0.0, 20.6, 21.2)) == [NavEvent.CLEARED]


def test_a_hold_facing_a_wall_looks_the_freer_way_each_period_then_resumes():
    guard = ObstacleGuard(CONFIG)
    for i in range(4):
        _evade_once(guard, 10.0 * i, 10.0)
    assert guard.phase is GuardPhase.HOLDING
    wall = Ranges(left=0.5, right=1.2, front=0.15, back=2.0)
    steps = _run(guard, wall, 0.0, 35.2, 56.0)
    looks = [(t, s.command) for t, s in steps if s.command.action is not Action.HEARTBEAT]
    assert [c for _, c in looks] == [Command(Action.RIGHT, 90), Command(Action.RIGHT, 90)]
    assert looks[1][0] - looks[0][0] == pytest.approx(CONFIG.hold_min_s, abs=0.21)
    assert _events(_run(guard, OPEN, 0.0, 56.0, 57.0)) == [NavEvent.RESUMED]
