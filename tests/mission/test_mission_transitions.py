"""Every row of the SPEC §4 table, and every request outside it refused with a reason and no change."""

from __future__ import annotations

import pytest
from mission_support import ROOMS, STAFF, Robot, S, actions, commands, lcd

from rdbot.mission import MissionConfig, MissionMachine, MissionState
from rdbot.protocol import Action
from rdbot.vocab import SYSTEM, Request


def _right_code(r: Robot):
    return r.keys(r.code() + "*")


def _open_after_code(r: Robot):
    r.keys(r.code() + "*")
    return r.m.hatch_opened(r.now)


def _home_low_battery(r: Robot):
    r.m.battery(15, r.now)
    return r.m.arrived(29, r.now)


def _home_with_queue(r: Robot):
    r.order("A2", "F-025")
    return r.m.arrived(29, r.now)


# (row, from, input, to, base commands of the input's outcome)
TABLE = [
    ("new order", S.MISSION_IDLE, lambda r: r.order("A1"), S.GOING_TO_KITCHEN, []),
    ("kitchen marker", S.GOING_TO_KITCHEN, lambda r: r.m.arrived(29, r.now), S.WAITING_LOADING, [lcd(4)]),
    (
        "loaded with tray",
        S.WAITING_LOADING,
        lambda r: (r.m.tray(True, r.now), r.do("kitchen_loaded"))[1],
        S.GOING_TO_ROOM,
        [(Action.CLOSE_SERVO, 0)],
    ),
    (
        "room marker",
        S.GOING_TO_ROOM,
        lambda r: r.m.arrived(24, r.now),
        S.WAITING_DELIVERY,
        [(Action.UNLOCK, 123456), lcd(3)],
    ),
    (
        "right code then *",
        S.WAITING_DELIVERY,
        _right_code,
        S.WAITING_DELIVERY,
        [lcd(101), lcd(102), lcd(103), lcd(104), lcd(105), lcd(106), lcd(1), (Action.OPEN_SERVO, 0)],
    ),
    ("hatch opened", S.WAITING_DELIVERY, _open_after_code, S.RETURNING_HOME, [(Action.CLOSE_SERVO, 0)]),
    ("home marker 29", S.RETURNING_HOME, lambda r: r.m.arrived(29, r.now), S.MISSION_IDLE, [lcd(4)]),
    ("home marker 0", S.RETURNING_HOME, lambda r: r.m.arrived(0, r.now), S.MISSION_IDLE, [lcd(4)]),
    ("home, battery < 20 %", S.RETURNING_HOME, _home_low_battery, S.NEEDS_CHARGE, [lcd(7)]),
    ("home, next order starts", S.RETURNING_HOME, _home_with_queue, S.GOING_TO_KITCHEN, [lcd(4)]),
    ("charged", S.NEEDS_CHARGE, lambda r: r.m.battery(80, r.now), S.MISSION_IDLE, [lcd(4)]),
    ("kitchen leg timeout", S.GOING_TO_KITCHEN, lambda r: r.m.tick(r.now + 600), S.RETURNING_HOME, []),
    ("room leg timeout", S.GOING_TO_ROOM, lambda r: r.m.tick(r.now + 600), S.RETURNING_HOME, []),
]


@pytest.mark.parametrize(
    ("start", "event", "end", "expected"), [row[1:] for row in TABLE], ids=[row[0] for row in TABLE]
)
def test_spec_table_row(robot, start, event, end, expected):
    robot.to_state(start)
    outcome = event(robot)
    assert robot.m.state is end
    assert commands(outcome) == expected
    assert outcome.error is None


def test_a_room_with_two_doors_is_reached_by_either_marker(robot):
    robot.to_state(S.GOING_TO_ROOM, room="F-034")
    assert robot.m.destination == 34
    robot.m.arrived(134, robot.now)
    assert robot.m.state is S.WAITING_DELIVERY


@pytest.mark.parametrize(
    ("state", "destination"),
    [
        (S.MISSION_IDLE, None),
        (S.GOING_TO_KITCHEN, 29),
        (S.WAITING_LOADING, None),
        (S.GOING_TO_ROOM, 24),
        (S.WAITING_DELIVERY, None),
        (S.RETURNING_HOME, 29),
        (S.NEEDS_CHARGE, None),
    ],
)
def test_destination_is_the_current_legs_marker_or_none_to_hold_still(robot, state, destination):
    assert robot.to_state(state).m.destination == destination


def test_a_new_order_draws_a_six_digit_code_from_secrets():
    codes = set()
    for _ in range(20):
        machine = MissionMachine(ROOMS)  # the default code source
        outcome = machine.request(Request("new_order", STAFF, {"order": {"id": "A1", "room": "F-024"}}), 0.0)
        (message,) = [m for m in outcome.messages if m.action == "order_code"]
        codes.add(message.data["code"])
    assert all(len(code) == 6 and code.isdigit() for code in codes)
    assert len(codes) > 10  # drawn afresh each time, not fixed


def test_state_changes_are_announced_to_staff_with_robot_status(robot):
    outcome = robot.order("A1")
    status = [m for m in outcome.messages if m.action == "robot_status"]
    assert [m.data["state"] for m in status] == ["GOING_TO_KITCHEN"]
    assert status[0].staff_only


REQUESTS = {
    "kitchen_loaded": {},
    "keypad": {"key": "1"},
    "unlock_keypad": {},
}
ALLOWED = {("kitchen_loaded", S.WAITING_LOADING), ("kitchen_loaded", S.HELD), ("keypad", S.WAITING_DELIVERY)}


@pytest.mark.parametrize(
    ("action", "state"), [(a, s) for a in REQUESTS for s in MissionState if (a, s) not in ALLOWED]
)
def test_requests_outside_the_table_are_refused_without_any_change(action, state):
    r = Robot().to_state(state)
    r.m.tray(True, r.now)
    before = r.m.saved()
    outcome = r.do(action, STAFF if action != "keypad" else SYSTEM, **REQUESTS[action])
    assert outcome.error and action in outcome.error
    assert actions(outcome) == ["error"]
    assert outcome.messages[0].data["msg"] == outcome.error
    assert outcome.records == () and outcome.base_commands == ()
    assert r.m.saved() == before


def test_loaded_while_going_to_the_room_names_both_states(robot):
    robot.to_state(S.GOING_TO_ROOM)
    outcome = robot.do("kitchen_loaded")
    assert outcome.error == "kitchen_loaded refused: the robot is GOING_TO_ROOM, not WAITING_LOADING or HELD"


FACTS = {
    "kitchen marker": lambda r: r.m.arrived(29, r.now),
    "room marker": lambda r: r.m.arrived(24, r.now),
    "other room's marker": lambda r: r.m.arrived(25, r.now),
    "corridor marker": lambda r: r.m.arrived(205, r.now),
    "hatch opened": lambda r: r.m.hatch_opened(r.now),
    "battery 50 %": lambda r: r.m.battery(50, r.now),
    "battery unknown": lambda r: r.m.battery(255, r.now),
    "tick": lambda r: r.m.tick(r.now + 1),
}
APPLIES = {
    ("kitchen marker", S.GOING_TO_KITCHEN),
    ("kitchen marker", S.RETURNING_HOME),
    ("room marker", S.GOING_TO_ROOM),
    ("hatch opened", S.WAITING_DELIVERY),
}


@pytest.mark.parametrize(
    ("fact", "state"), [(f, s) for f in FACTS for s in MissionState if (f, s) not in APPLIES]
)
def test_robot_facts_that_do_not_apply_change_nothing_and_say_nothing(fact, state):
    r = Robot().to_state(state)
    before = r.m.saved()
    outcome = FACTS[fact](r)
    assert not outcome
    assert r.m.saved() == before


def test_a_home_distinct_from_the_kitchen_is_where_the_robot_returns():
    r = Robot(MissionConfig(kitchen_marker=129, home_markers=(29,)))
    r.m.tray(False, 0)
    r.order("A1")
    assert r.m.destination == 129
    r.do("order_cancelled", id="A1")
    assert r.m.state is S.RETURNING_HOME and r.m.destination == 29
