"""The 10-minute leg timeout: a kitchen or room leg fails and goes home; the way home keeps trying."""

from __future__ import annotations

import pytest
from mission_support import Robot, S, audit_events

from rdbot.mission import MissionConfig


@pytest.mark.parametrize("state", [S.GOING_TO_KITCHEN, S.GOING_TO_ROOM])
def test_a_leg_not_finished_in_ten_minutes_fails_the_order_and_goes_home(robot, state):
    robot.to_state(state)
    assert not robot.m.tick(robot.now + 599.9)
    outcome = robot.m.tick(robot.now + 600)
    assert robot.m.state is S.RETURNING_HOME and robot.m.current_order is None
    row = outcome.records[0].data
    assert row["status"] == "failed" and row["ended_by"] == "robot"
    assert row["reason"].startswith("timeout:") and "not reached in 600 s" in row["reason"]
    assert audit_events(outcome) == ["failed", "alert"]
    assert any(m.action == "alert" and m.staff_only for m in outcome.messages)


def test_each_leg_has_its_own_ten_minutes(robot):
    robot.to_state(S.GOING_TO_KITCHEN)
    robot.later(500)
    robot.m.arrived(29, robot.now)
    robot.m.tray(True, robot.now)
    robot.do("kitchen_loaded")
    assert not robot.m.tick(robot.now + 599)
    assert robot.m.state is S.GOING_TO_ROOM


def test_the_way_home_alerts_every_ten_minutes_but_keeps_going(robot):
    robot.to_state(S.RETURNING_HOME)
    first = robot.m.tick(robot.now + 600)
    assert robot.m.state is S.RETURNING_HOME
    assert audit_events(first) == ["alert"] and "not reached within 600 s" in first.messages[0].data["msg"]
    assert not robot.m.tick(robot.now + 1100)
    assert robot.m.tick(robot.now + 1200)


@pytest.mark.parametrize("state", [S.WAITING_LOADING, S.WAITING_DELIVERY, S.MISSION_IDLE, S.NEEDS_CHARGE])
def test_waiting_states_do_not_time_out(robot, state):
    robot.to_state(state)
    later = robot.m.tick(robot.now + 3600)
    assert not later.records and not later.messages
    assert robot.m.state is state


def test_the_timeout_comes_from_the_config():
    r = Robot(MissionConfig(leg_timeout_s=30)).to_state(S.GOING_TO_KITCHEN)
    r.m.tick(r.now + 30)
    assert r.m.state is S.RETURNING_HOME
