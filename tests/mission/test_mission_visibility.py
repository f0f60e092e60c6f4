"""Patients see only their own room's delivery (its state and its code); staff see everything."""

from __future__ import annotations

from mission_support import PATIENT_24, PATIENT_25, STAFF, Robot, S

from rdbot.mission import Outcome


def _two_deliveries() -> tuple[Robot, Outcome]:
    r = Robot()
    total = Outcome()
    total += r.m.battery(90, 0)
    total += r.m.tray(True, 0)
    total += r.order("A1", "F-024")
    total += r.order("B1", "F-025")
    total += r.m.arrived(29, r.later(1).now)
    total += r.do("kitchen_loaded")
    total += r.m.tray(False, r.now)  # vanishes in transit: staff alert
    total += r.m.tray(True, r.later(1).now)  # and is put back
    total += r.m.arrived(24, r.later(1).now)
    total += r.keys("000000*")
    total += r.keys("123456*")
    total += r.m.hatch_opened(r.now)
    total += r.m.arrived(29, r.later(1).now)
    assert r.m.state is S.GOING_TO_KITCHEN and r.m.current_order.id == "B1"
    return r, total


def test_a_patient_never_sees_another_rooms_order_or_code():
    _, total = _two_deliveries()
    seen = [m for m in total.messages if m.visible_to(PATIENT_25)]
    assert seen, "patient 25 sees their own order"
    assert all(m.room == "F-025" for m in seen)
    assert not any("123456" in str(m.data) or "A1" in str(m.data) for m in seen)
    assert any(m.action == "order_code" and m.data["code"] == "234567" for m in seen)


def test_a_patient_sees_their_delivery_from_code_to_confirmation():
    _, total = _two_deliveries()
    seen = [m.action for m in total.messages if m.visible_to(PATIENT_24)]
    assert seen[0] == "order_code" and "delivery_confirmed" in seen
    assert "alert" not in seen and "robot_status" not in seen and "error" not in seen


def test_staff_see_every_message():
    _, total = _two_deliveries()
    assert all(m.visible_to(STAFF) for m in total.messages)
    assert {"alert", "robot_status", "order_queued", "order_code"} <= {m.action for m in total.messages}


def test_a_patients_error_goes_back_to_that_patient_only():
    r = Robot().to_state(S.WAITING_DELIVERY)
    (message,) = r.keys("E", actor=PATIENT_24).messages
    assert message.visible_to(PATIENT_24) and not message.visible_to(PATIENT_25)
