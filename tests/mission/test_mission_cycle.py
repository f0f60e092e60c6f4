"""A whole delivery with plain values: what staff, the patient, the base and the store each receive."""

from __future__ import annotations

from mission_support import PATIENT_24, STAFF, S, actions, audit_events, commands, lcd

from rdbot.protocol import Action
from rdbot.vocab import SYSTEM


def test_the_full_delivery_cycle(robot):
    m = robot.m
    m.battery(90, 0.0)
    m.tray(False, 0.0)

    created = robot.order("A1", "F-024")
    assert m.state is S.GOING_TO_KITCHEN and m.destination == 29
    assert actions(created) == ["order_code", "status_update", "robot_status"]
    assert created.messages[0].data == {"id": "A1", "room": "F-024", "code": "123456"}
    assert audit_events(created) == ["created", "started"]
    assert [r.kind for r in created.records] == ["order", "audit", "audit", "mission"]
    assert created.records[0].data["status"] == "active"

    robot.later(60)
    at_kitchen = m.arrived(29, robot.now)
    assert m.state is S.WAITING_LOADING and m.destination is None
    assert audit_events(at_kitchen) == ["arrived"]

    m.tray(True, robot.later(30).now)
    loaded = robot.do("kitchen_loaded")
    assert m.state is S.GOING_TO_ROOM and m.destination == 24
    assert commands(loaded) == [(Action.CLOSE_SERVO, 0)]
    assert loaded.records[0].data["loaded_by"] == "infirmier"

    robot.later(120)
    at_door = m.arrived(24, robot.now)
    assert m.state is S.WAITING_DELIVERY
    assert commands(at_door) == [(Action.UNLOCK, 123456), lcd(3)]
    assert [msg.data["state"] for msg in at_door.messages if msg.action == "status_update"] == [
        "WAITING_DELIVERY"
    ]

    robot.later(20)
    typed = robot.keys("123456*", actor=PATIENT_24)
    assert commands(typed)[-2:] == [lcd(1), (Action.OPEN_SERVO, 0)]
    assert m.current_order.opened_by == "patient 24"
    assert audit_events(typed) == ["code_attempt"]

    delivered = m.tray(False, robot.now)  # the tray leaving after the right code is the delivery
    repeats = [m.hatch_opened(robot.later(0.05).now) for _ in range(3)]  # then event 2 comes 3 times
    assert not any(repeats)
    assert m.state is S.RETURNING_HOME and m.destination == 29
    assert commands(delivered) == [(Action.CLOSE_SERVO, 0)]
    assert audit_events(delivered) == ["hatch_opened", "tray_removed", "delivered"]
    assert delivered.records[0].data["status"] == "delivered"
    assert delivered.records[0].data["code"] is None  # no code survives a closed order

    home = m.arrived(29, robot.later(100).now)
    assert m.state is S.MISSION_IDLE
    assert audit_events(home) == ["arrived"]
    assert m.current_order is None and m.queue == ()


def test_records_come_in_the_order_the_store_needs_order_rows_first(robot):
    robot.to_state(S.GOING_TO_ROOM)
    outcome = robot.m.arrived(24, robot.now)
    kinds = [r.kind for r in outcome.records]
    assert kinds == sorted(kinds, key=["order", "audit", "mission"].index)
    assert outcome.records[-1].data["state"] == "WAITING_DELIVERY"


def test_audit_ids_are_unique_and_no_audit_record_holds_the_code(robot):
    m = robot.m
    records = []
    robot.to_state(S.WAITING_DELIVERY)
    records += robot.keys("999999*").records
    records += robot.keys("123456*").records
    records += m.hatch_opened(robot.now).records
    records += m.arrived(29, robot.now).records
    audit = [r for r in records if r.kind == "audit"]
    assert len({r.data["id"] for r in audit}) == len(audit)
    assert not any("123456" in str(r.data) or "999999" in str(r.data) for r in audit)
    attempts = [r.data["detail"] for r in audit if r.data["event"] == "code_attempt"]
    assert attempts == ["wrong (1 of 5)", "right"]


def test_the_status_snapshot_shows_everything_but_codes(robot):
    robot.to_state(S.GOING_TO_ROOM)
    robot.order("A2", "F-025")
    status = robot.m.status()
    assert status["state"] == "GOING_TO_ROOM" and status["destination"] == 24
    assert status["order"]["id"] == "A1" and [o["id"] for o in status["queue"]] == ["A2"]
    assert status["tray"] is True and status["battery"] == 90
    assert "123456" not in str(status) and "234567" not in str(status)


def test_staff_and_system_actors_are_named_in_the_audit(robot):
    outcome = robot.order("A1")
    assert [(r.data["actor"], r.data["role"]) for r in outcome.records if r.kind == "audit"] == [
        (STAFF.name, "staff"),
        (SYSTEM.name, "system"),
    ]
