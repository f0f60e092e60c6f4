"""Resuming after a restart: the mission comes back in its state, moving legs restart, codes stay valid."""

from __future__ import annotations

import pytest
from mission_support import ROOMS, Robot, S, audit_events, commands, lcd

from rdbot.mission import MissionMachine, MissionState, Order, OrderStatus, Outcome, SavedMission
from rdbot.protocol import Action


def _restarted(r: Robot, first_tray: bool | None = True) -> tuple[Robot, Outcome]:
    """A fresh machine restored from `r`'s saved mission, then the base's first tray reading (if any)."""
    fresh = Robot()
    outcome = fresh.m.restore(r.m.saved(), 5.0)
    fresh.now = 5.0
    if first_tray is not None:
        outcome += fresh.m.tray(first_tray, 5.0)
    return fresh, outcome


@pytest.mark.parametrize("state", list(MissionState))
def test_every_state_comes_back_as_it_was_with_its_queue(state):
    r = Robot().to_state(state)
    r.order("Q1", "F-025")  # from IDLE it starts at once
    saved = r.m.saved()
    fresh, outcome = _restarted(r)
    assert fresh.m.saved() == saved
    assert audit_events(outcome)[0] == "resumed"
    assert any(m.action == "robot_status" for m in outcome.messages)


@pytest.mark.parametrize("state", [S.GOING_TO_KITCHEN, S.GOING_TO_ROOM, S.RETURNING_HOME])
def test_a_moving_leg_restarts_toward_the_same_marker_with_a_fresh_timeout(state):
    r = Robot().to_state(state)
    destination = r.m.destination
    fresh, outcome = _restarted(r)
    assert fresh.m.destination == destination
    alerts = [m.data["msg"] for m in outcome.messages if m.action == "alert"]
    assert any("position is uncertain until the next marker" in text for text in alerts)
    assert not fresh.m.tick(5.0 + 599)
    assert fresh.m.tick(5.0 + 600)


def test_a_code_issued_before_the_restart_still_opens_the_hatch():
    r = Robot().to_state(S.GOING_TO_ROOM)
    fresh, _ = _restarted(r)
    fresh.m.arrived(24, fresh.now)
    assert commands(fresh.keys("123456*"))[-1] == (Action.OPEN_SERVO, 0)


def test_waiting_for_the_code_resends_unlock_and_keeps_the_count_of_wrong_codes():
    r = Robot().to_state(S.WAITING_DELIVERY)
    r.keys("000000*" * 4)
    fresh, outcome = _restarted(r)
    assert commands(outcome) == [(Action.UNLOCK, 123456), lcd(3)]
    locking = fresh.keys("000000*")
    assert "keypad_locked" in audit_events(locking)


def test_a_locked_keypad_stays_locked_for_a_full_lockout_after_restart():
    r = Robot().to_state(S.WAITING_DELIVERY)
    r.keys("000000*" * 5)
    fresh, _ = _restarted(r)
    assert fresh.keys("1").error.startswith("keypad refused: locked")
    assert fresh.m.tick(5.0 + 300)


def test_an_accepted_code_reopens_the_hatch():
    r = Robot().to_state(S.WAITING_DELIVERY)
    r.keys("123456*")
    _, outcome = _restarted(r)
    assert commands(outcome) == [(Action.UNLOCK, 123456), (Action.OPEN_SERVO, 0)]


def test_a_returning_tray_is_still_expected_home():
    r = Robot().to_state(S.GOING_TO_ROOM)
    r.do("order_cancelled", id="A1")
    fresh, _ = _restarted(r)
    assert commands(fresh.m.arrived(29, fresh.now))[:2] == [(Action.UNLOCK, 0), (Action.OPEN_SERVO, 0)]


@pytest.mark.parametrize("state", [S.GOING_TO_ROOM, S.WAITING_DELIVERY])
def test_a_loaded_mission_without_its_tray_after_restart_is_held_not_delivered(state):
    r = Robot().to_state(state)
    if state is S.WAITING_DELIVERY:
        r.keys(r.code() + "*")  # the right code was in before the restart
    fresh, resumed = _restarted(r, first_tray=None)
    assert not resumed.base_commands and fresh.m.destination is None  # nothing done before the base speaks
    outcome = fresh.m.tray(False, fresh.now)
    assert fresh.m.state is S.HELD and fresh.m.destination is None
    alert = next(m for m in outcome.messages if m.action == "alert")
    assert alert.data["msg"].startswith("tray missing after restart: order A1 for room F-024 is held")
    assert not fresh.m.hatch_opened(fresh.now)  # event 2 now is no delivery
    assert fresh.do("keypad", key="1").error  # nor is the keypad open
    assert fresh.m.current_order.status is OrderStatus.LOADED
    back = fresh.do("kitchen_loaded")  # staff put the tray back and confirm
    assert back.error and "the tray button reads 0 (no tray)" in back.error
    fresh.m.tray(True, fresh.later(1).now)
    assert not fresh.do("kitchen_loaded").error and fresh.m.state is S.GOING_TO_ROOM


def test_a_loaded_mission_with_its_tray_after_restart_resumes_at_the_first_reading():
    r = Robot().to_state(S.WAITING_DELIVERY)
    fresh, _ = _restarted(r, first_tray=None)
    outcome = fresh.m.tray(True, fresh.now)
    assert commands(outcome)[:2] == [(Action.UNLOCK, int(r.code())), (Action.LCD_MSG, 3)]
    fresh.keys(fresh.code() + "*")
    assert fresh.m.hatch_opened(fresh.now) and fresh.m.state is S.RETURNING_HOME


def test_a_held_order_cancelled_goes_home_with_no_tray_to_return():
    r = Robot().to_state(S.HELD)
    r.do("order_cancelled", id="A1")
    assert r.m.state is S.RETURNING_HOME and r.m.saved().returning_tray is None


def test_restore_only_on_a_fresh_machine():
    r = Robot().to_state(S.GOING_TO_KITCHEN)
    with pytest.raises(ValueError, match="restore\\(\\) takes a fresh MissionMachine"):
        r.m.restore(SavedMission(), 0.0)


@pytest.mark.parametrize(
    ("saved", "message"),
    [
        (SavedMission(state=S.GOING_TO_ROOM), "a saved GOING_TO_ROOM mission needs its order loaded, got no"),
        (
            SavedMission(state=S.GOING_TO_ROOM, current=Order("A1", "F-024", OrderStatus.ACTIVE, "x")),
            "needs its order loaded, got order 'A1' active",
        ),
        (
            SavedMission(current=Order("A1", "F-024", OrderStatus.ACTIVE, "x", "123456")),
            "a saved MISSION_IDLE mission has no current order",
        ),
        (
            SavedMission(queue=(Order("A1", "F-999", OrderStatus.QUEUED, "x", "123456"),)),
            "saved order 'A1' is for room 'F-999', which this site does not have",
        ),
    ],
)
def test_an_inconsistent_saved_mission_is_refused_clearly(saved, message):
    with pytest.raises(ValueError, match=message):
        MissionMachine(ROOMS).restore(saved, 0.0)


def test_ids_known_before_the_restart_stay_used():
    r = Robot().to_state(S.RETURNING_HOME)
    fresh, _ = _restarted(r)
    assert "already used" in fresh.order("A1").error
