"""Staff cancel from every state; a loaded tray stays locked aboard, goes home, and staff unload it."""

from __future__ import annotations

import pytest
from mission_support import PATIENT_24, S, actions, audit_events, commands, lcd

from rdbot.protocol import Action

# (state, state after cancelling A1, A1's tray comes home, base commands); None: nothing to cancel
CANCEL = [
    (S.MISSION_IDLE, None, False, []),
    (S.GOING_TO_KITCHEN, S.RETURNING_HOME, False, []),
    (S.WAITING_LOADING, S.MISSION_IDLE, False, [lcd(4)]),  # already home: the kitchen is home
    (S.GOING_TO_ROOM, S.RETURNING_HOME, True, []),  # hatch stays locked
    (S.WAITING_DELIVERY, S.RETURNING_HOME, True, [(Action.CLOSE_SERVO, 0), lcd(4)]),
    (S.RETURNING_HOME, None, False, []),  # A1 is delivered
    (S.NEEDS_CHARGE, None, False, []),
]


@pytest.mark.parametrize(("state", "after", "tray_home", "expected"), CANCEL, ids=[str(c[0]) for c in CANCEL])
def test_cancel_the_current_order_in_every_state(robot, state, after, tray_home, expected):
    robot.to_state(state)
    before = robot.m.saved()
    outcome = robot.do("order_cancelled", id="A1", reason="patient discharged")
    if after is None:
        assert outcome.error in (
            "order_cancelled refused: there is no order 'A1'",
            "order_cancelled refused: order 'A1' is already closed (delivered, cancelled or failed)",
        )
        assert robot.m.saved() == before
        return
    assert outcome.error is None
    assert robot.m.state is after and robot.m.current_order is None
    assert commands(outcome) == expected
    row = outcome.records[0].data
    assert (row["id"], row["status"], row["code"], row["ended_by"]) == ("A1", "cancelled", None, "infirmier")
    assert row["reason"] == "cancelled by infirmier: patient discharged"
    assert audit_events(outcome)[:2] == ["cancelled", "alert"]
    (alert,) = [m for m in outcome.messages if m.action == "alert"]
    assert alert.staff_only
    assert ("its tray stays locked aboard; unload it at the kitchen" in alert.data["msg"]) is tray_home
    assert robot.m.saved().returning_tray == ("A1" if tray_home else None)


@pytest.mark.parametrize("state", [S.GOING_TO_KITCHEN, S.GOING_TO_ROOM, S.WAITING_DELIVERY, S.NEEDS_CHARGE])
def test_cancel_a_queued_order_leaves_the_mission_alone(robot, state):
    robot.to_state(state)
    robot.order("A2", "F-025")
    robot.order("A3", "F-034")
    outcome = robot.do("order_cancelled", id="A2")
    assert robot.m.state is state
    assert [o.id for o in robot.m.queue] == ["A3"]
    assert outcome.records[0].data["status"] == "cancelled"
    assert audit_events(outcome) == ["cancelled"]
    assert "status_update" in actions(outcome) and outcome.messages[0].room == "F-025"


def test_a_returned_tray_is_opened_at_home_for_staff_to_take_out(robot):
    robot.to_state(S.GOING_TO_ROOM)
    robot.do("order_cancelled", id="A1")
    home = robot.m.arrived(29, robot.later(60).now)
    assert commands(home) == [(Action.UNLOCK, 0), (Action.OPEN_SERVO, 0), lcd(4)]
    assert audit_events(home) == ["arrived", "tray_returned", "alert"]
    assert robot.m.state is S.MISSION_IDLE and robot.m.saved().returning_tray is None


def test_cancel_after_the_code_relocks_the_hatch(robot):
    robot.to_state(S.WAITING_DELIVERY)
    robot.keys("123456*")
    outcome = robot.do("order_cancelled", id="A1")
    assert commands(outcome)[0] == (Action.CLOSE_SERVO, 0)
    assert robot.m.state is S.RETURNING_HOME


def test_cancel_then_the_next_order_starts_from_the_kitchen(robot):
    robot.to_state(S.WAITING_LOADING)
    robot.order("A2", "F-025")
    robot.do("order_cancelled", id="A1")
    assert robot.m.state is S.GOING_TO_KITCHEN and robot.m.current_order.id == "A2"


@pytest.mark.parametrize(
    ("fields", "reason"),
    [
        ({}, "order_cancelled: `id` must be 1-40 letters, digits, '.', '_' or '-', got None"),
        ({"id": ["A1"]}, "got ['A1']"),
        ({"id": "ZZ"}, "order_cancelled refused: there is no order 'ZZ'"),
    ],
)
def test_bad_cancels_are_refused(robot, fields, reason):
    robot.to_state(S.GOING_TO_ROOM)
    outcome = robot.do("order_cancelled", **fields)
    assert reason in outcome.error and robot.m.state is S.GOING_TO_ROOM


def test_a_patient_cannot_cancel(robot):
    robot.to_state(S.GOING_TO_ROOM)
    assert robot.do("order_cancelled", PATIENT_24, id="A1").error
    assert robot.m.state is S.GOING_TO_ROOM
