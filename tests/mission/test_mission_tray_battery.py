"""The tray button and the battery: the tray must be aboard to leave; charge at home; abort en route."""

from __future__ import annotations

import pytest
from mission_support import Robot, S, actions, audit_events, commands, lcd

from rdbot.mission import MissionConfig
from rdbot.protocol import Action


def test_loaded_is_refused_while_the_button_reads_zero(robot):
    robot.to_state(S.WAITING_LOADING)
    outcome = robot.do("kitchen_loaded")
    assert outcome.error == (
        "kitchen_loaded refused: the tray button reads 0 (no tray): put the tray on the robot, then confirm"
    )
    assert robot.m.state is S.WAITING_LOADING


def test_loaded_is_refused_before_any_telemetry():
    r = Robot()
    r.order("A1")
    r.m.arrived(29, r.now)
    assert "the tray button has not been read yet" in r.do("kitchen_loaded").error


@pytest.mark.parametrize("state", [S.GOING_TO_ROOM, S.WAITING_DELIVERY])
def test_a_tray_vanishing_in_transit_alerts_staff_once(robot, state):
    robot.to_state(state)
    outcome = robot.m.tray(False, robot.now)
    assert actions(outcome) == ["alert"] and outcome.messages[0].staff_only
    assert "the tray of order A1 vanished" in outcome.messages[0].data["msg"]
    assert not robot.m.tray(False, robot.now)  # the same reading again
    assert robot.m.state is state  # staff decide: cancel, or carry on


def test_taking_the_tray_after_the_right_code_is_the_delivery_not_an_alarm(robot):
    robot.to_state(S.WAITING_DELIVERY)
    robot.keys("123456*")
    taken = robot.m.tray(False, robot.now)  # event 2 may be lost on the wire: the button says it all
    assert not [m for m in taken.messages if m.action == "alert"]
    assert [m.action for m in taken.messages if m.action == "delivery_confirmed"] == ["delivery_confirmed"]
    assert robot.m.state is S.RETURNING_HOME


def test_at_the_door_the_hatch_command_is_sent_again_until_it_takes(robot):
    robot.to_state(S.WAITING_DELIVERY)
    assert commands(robot.m.tick(robot.later(2.0).now)) == [(Action.UNLOCK, 123456)]
    assert not robot.m.tick(robot.later(1.0).now)
    robot.keys("123456*")
    assert commands(robot.m.tick(robot.later(2.0).now)) == [(Action.UNLOCK, 123456), (Action.OPEN_SERVO, 0)]


def test_a_returning_tray_that_vanishes_alerts(robot):
    robot.to_state(S.GOING_TO_ROOM)
    robot.do("order_cancelled", id="A1")
    assert "vanished" in robot.m.tray(False, robot.now).messages[0].data["msg"]


def test_the_tray_leaving_at_the_kitchen_or_idle_is_normal(robot):
    robot.to_state(S.WAITING_LOADING)
    robot.m.tray(True, robot.now)
    assert not robot.m.tray(False, robot.now)


def test_low_battery_at_home_needs_charge_and_blocks_missions(robot):
    robot.to_state(S.MISSION_IDLE)
    outcome = robot.m.battery(19, robot.now)
    assert robot.m.state is S.NEEDS_CHARGE and commands(outcome) == [lcd(7)]
    robot.order("A1")
    assert robot.m.state is S.NEEDS_CHARGE and robot.m.destination is None
    robot.m.battery(50, robot.now)
    assert robot.m.state is S.NEEDS_CHARGE
    robot.m.battery(85, robot.now)
    assert robot.m.state is S.GOING_TO_KITCHEN


def test_twenty_percent_is_enough_at_home(robot):
    robot.to_state(S.MISSION_IDLE)
    assert not robot.m.battery(20, robot.now)
    assert robot.m.state is S.MISSION_IDLE


@pytest.mark.parametrize(("state", "tray_home"), [(S.GOING_TO_KITCHEN, False), (S.GOING_TO_ROOM, True)])
def test_critical_battery_en_route_aborts_home(robot, state, tray_home):
    robot.to_state(state)
    assert not robot.m.battery(10, robot.now)
    outcome = robot.m.battery(9, robot.now)
    assert robot.m.state is S.RETURNING_HOME
    assert outcome.records[0].data["status"] == "failed"
    assert outcome.records[0].data["reason"] == "battery 9 % fell below the critical 10 %"
    assert audit_events(outcome) == ["failed", "alert"]
    assert (robot.m.saved().returning_tray == "A1") is tray_home
    home = robot.m.arrived(29, robot.now)
    assert robot.m.state is S.NEEDS_CHARGE and commands(home)[-1] == lcd(7)


def test_a_low_battery_on_the_way_home_only_matters_at_home(robot):
    robot.to_state(S.RETURNING_HOME)
    assert not robot.m.battery(5, robot.now)
    assert robot.m.state is S.RETURNING_HOME


def test_an_unknown_battery_never_blocks(robot):
    robot.to_state(S.RETURNING_HOME)
    robot.m.battery(None, robot.now)
    robot.m.arrived(29, robot.now)
    assert robot.m.state is S.MISSION_IDLE


@pytest.mark.parametrize("pct", [101, -1, "50", 2.5, True])
def test_an_impossible_battery_reading_is_an_error_not_a_crash(robot, pct):
    outcome = robot.m.battery(pct, robot.now)
    assert outcome.error == f"battery must be a percentage 0..100 or 255, got {pct!r}"
    assert robot.m.state is S.MISSION_IDLE


def test_battery_levels_come_from_the_config():
    r = Robot(MissionConfig(battery_low_pct=30, battery_charged_pct=60, battery_critical_pct=25))
    r.m.battery(29, 0)
    assert r.m.state is S.NEEDS_CHARGE
    r.m.battery(60, 0)
    assert r.m.state is S.MISSION_IDLE


def test_reaching_the_goal_without_its_marker_alerts_staff_and_keeps_waiting(robot):
    robot.to_state(S.GOING_TO_ROOM)
    outcome = robot.m.reached_without_marker(robot.now)
    assert robot.m.state is S.GOING_TO_ROOM
    assert actions(outcome) == ["alert"] and audit_events(outcome) == ["alert"]
    assert "marker 24 was not seen" in outcome.messages[0].data["msg"]


def test_reaching_a_goal_while_holding_still_is_no_news(robot):
    robot.to_state(S.WAITING_LOADING)
    assert not robot.m.reached_without_marker(robot.now)
