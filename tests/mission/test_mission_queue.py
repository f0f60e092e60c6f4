"""The FIFO queue (at most 5 waiting), and bad orders refused: nothing changes, the reason is told."""

from __future__ import annotations

import pytest
from mission_support import PATIENT_24, STAFF, Robot, S, actions

from rdbot.mission import MissionConfig
from rdbot.vocab import SYSTEM, Request


def test_orders_arriving_while_busy_wait_in_order_of_arrival(robot):
    robot.to_state(S.GOING_TO_ROOM)
    outcome = robot.order("A2", "F-025")
    assert actions(outcome)[:2] == ["order_code", "order_queued"]
    assert outcome.messages[1].data["position"] == 1
    robot.order("A3", "F-034")
    assert [o.id for o in robot.m.queue] == ["A2", "A3"]
    assert all(o.status == "queued" for o in robot.m.queue)


def test_the_next_order_starts_by_itself_after_returning_home(robot):
    robot.to_state(S.RETURNING_HOME)
    robot.order("A2", "F-025")
    robot.order("A3", "F-034")
    robot.m.arrived(29, robot.now)
    assert robot.m.state is S.GOING_TO_KITCHEN
    assert robot.m.current_order.id == "A2" and robot.m.current_order.status == "active"
    assert [o.id for o in robot.m.queue] == ["A3"]


def test_a_full_queue_refuses_with_robot_busy_and_a_clear_text(robot):
    robot.to_state(S.GOING_TO_KITCHEN)
    for n in range(5):
        assert robot.order(f"Q{n}").error is None
    before = robot.m.saved()
    outcome = robot.order("Q5")
    assert actions(outcome) == ["robot_busy"]
    assert "queue is full (5 orders waiting)" in outcome.error
    assert outcome.messages[0].data["msg"] == outcome.error
    assert outcome.records == ()
    assert robot.m.saved() == before


def test_the_queue_limit_is_configurable():
    r = Robot(MissionConfig(queue_limit=1)).to_state(S.GOING_TO_KITCHEN)
    assert r.order("A2").error is None
    assert "queue is full (1 orders waiting)" in r.order("A3").error


def test_orders_are_queued_while_charging_and_start_once_charged(robot):
    robot.to_state(S.NEEDS_CHARGE)
    robot.order("A1")
    assert robot.m.state is S.NEEDS_CHARGE and [o.id for o in robot.m.queue] == ["A1"]
    robot.m.battery(79, robot.now)
    assert robot.m.state is S.NEEDS_CHARGE
    robot.m.battery(80, robot.now)
    assert robot.m.state is S.GOING_TO_KITCHEN and robot.m.current_order.id == "A1"


@pytest.mark.parametrize(
    ("fields", "reason"),
    [
        ({}, "new_order needs field 'order': an object with 'id' and 'room'"),
        ({"order": "A1"}, "new_order needs field 'order'"),
        ({"order": {"room": "F-024"}}, "new_order: `id` must be 1-40 letters"),
        ({"order": {"id": "", "room": "F-024"}}, "new_order: `id` must be 1-40 letters"),
        ({"order": {"id": "x" * 65, "room": "F-024"}}, "must be 1-40 letters"),
        ({"order": {"id": None, "room": "F-024"}}, "got None"),
        ({"order": {"id": "A9"}}, "new_order: unknown room None; this site's rooms are F-024, F-025, F-034"),
        ({"order": {"id": "A9", "room": "F-099"}}, "unknown room 'F-099'"),
        ({"order": {"id": "A9", "room": 24}}, "unknown room 24"),
        ({"order": {"id": "A1", "room": "F-025"}}, "order id 'A1' is already used; give each order a new id"),
    ],
)
def test_bad_new_orders_are_refused_and_change_nothing(robot, fields, reason):
    robot.to_state(S.GOING_TO_KITCHEN)
    before = robot.m.saved()
    outcome = robot.do("new_order", **fields)
    assert reason in outcome.error
    assert actions(outcome) == ["error"] and outcome.records == ()
    assert robot.m.saved() == before


def test_a_numeric_order_id_is_taken_as_text(robot):
    robot.do("new_order", order={"id": 17, "room": "F-024"})
    assert robot.m.current_order.id == "17"
    assert "already used" in robot.do("new_order", order={"id": "17", "room": "F-025"}).error


def test_ids_of_finished_orders_stay_used(robot):
    robot.to_state(S.RETURNING_HOME)
    robot.m.arrived(29, robot.now)
    assert "already used" in robot.order("A1").error


def test_patients_cannot_order_load_cancel_or_unlock(robot):
    robot.to_state(S.WAITING_LOADING)
    for action, fields in [
        ("new_order", {"order": {"id": "P1", "room": "F-024"}}),
        ("kitchen_loaded", {}),
        ("order_cancelled", {"id": "A1"}),
        ("unlock_keypad", {}),
    ]:
        outcome = robot.do(action, PATIENT_24, **fields)
        assert outcome.error == (
            f"{action} refused: not allowed for a patient:"
            " only staff may do this; a patient may use the keypad"
        )
        assert outcome.messages[0].room == "F-024"  # told to that patient only
    assert robot.m.state is S.WAITING_LOADING


def test_the_system_actor_may_order_like_staff(robot):
    assert robot.order("S1", actor=SYSTEM).error is None


def test_an_unknown_action_is_refused_with_the_known_ones(robot):
    outcome = robot.do("launch_rocket")
    assert outcome.error.startswith("unknown action 'launch_rocket': expected one of ['keypad',")


def test_loaded_naming_another_order_is_refused(robot):
    robot.to_state(S.WAITING_LOADING)
    robot.m.tray(True, robot.now)
    outcome = robot.do("kitchen_loaded", id="B7")
    assert outcome.error == "kitchen_loaded refused: the robot is waiting for order 'A1', not 'B7'"
    assert robot.do("kitchen_loaded", id="A1").error is None


def test_errors_go_to_staff_only_when_staff_asked(robot):
    outcome = robot.do("kitchen_loaded", STAFF)
    assert outcome.messages[0].staff_only and outcome.messages[0].room is None


def test_fields_that_are_not_an_object_are_refused(robot):
    outcome = robot.m.request(Request("new_order", STAFF, ["A1"]), 0.0)
    assert outcome.error == "new_order: the request's fields must be an object, got ['A1']"
