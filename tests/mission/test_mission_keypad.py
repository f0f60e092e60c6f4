"""The keypad: stars on the LCD, `*` validates, `#` clears, A-D ignored, lockout after 5 wrong codes."""

from __future__ import annotations

import pytest
from mission_support import PATIENT_24, PATIENT_25, Robot, S, actions, audit_events, commands, lcd

from rdbot.mission import MissionConfig, parse_key
from rdbot.mission.keypad import Keypad, Press
from rdbot.protocol import Action


@pytest.fixture
def waiting(robot):
    return robot.to_state(S.WAITING_DELIVERY)


def test_digits_show_as_stars_up_to_six(waiting):
    outcome = waiting.keys("1234567")
    assert commands(outcome) == [lcd(101), lcd(102), lcd(103), lcd(104), lcd(105), lcd(106)]


def test_hash_clears_and_a_to_d_are_ignored(waiting):
    assert commands(waiting.keys("12#")) == [lcd(101), lcd(102), lcd(100)]
    assert not waiting.keys("ABCD")
    assert commands(waiting.keys("123456*"))[-2:] == [lcd(1), (Action.OPEN_SERVO, 0)]


def test_star_with_nothing_typed_is_not_an_attempt(waiting):
    assert not waiting.keys("*")
    assert waiting.m.saved().keypad_failures == 0


def test_a_wrong_code_shows_code_faux_then_entrez_le_code(waiting):
    outcome = waiting.keys("111111*")
    assert commands(outcome)[-2:] == [lcd(2), lcd(3)]
    assert audit_events(outcome) == ["code_attempt"]
    assert waiting.m.state is S.WAITING_DELIVERY
    assert outcome.records[-1].kind == "mission" and outcome.records[-1].data["keypad_failures"] == 1


def test_five_wrong_codes_lock_the_keypad_and_alert_staff(waiting):
    for _ in range(4):
        waiting.keys("111111*")
    locking = waiting.keys("111111*")
    assert audit_events(locking) == ["code_attempt", "keypad_locked", "alert"]
    (alert,) = [m for m in locking.messages if m.action == "alert"]
    assert alert.staff_only
    assert "keypad locked for 300 s after 5 wrong codes at room F-024" in alert.data["msg"]
    refused = waiting.keys("1")
    assert refused.error.startswith("keypad refused: locked after 5 wrong codes; it unlocks in 300 s")
    assert waiting.m.status()["keypad_locked"]


def test_the_right_code_is_refused_while_locked(waiting):
    waiting.keys("111111*" * 5)
    waiting.keys("123456*")
    assert waiting.m.current_order.opened_by is None


def test_the_lock_ends_after_its_time_with_fresh_attempts(waiting):
    waiting.keys("111111*" * 5)
    still_locked = waiting.m.tick(waiting.now + 299.9)
    assert not still_locked.records and not still_locked.messages  # only the door's UNLOCK, repeated
    unlocked = waiting.m.tick(waiting.now + 300)
    assert audit_events(unlocked) == ["keypad_unlocked"]
    assert commands(unlocked)[0] == lcd(3)
    waiting.later(300)
    assert commands(waiting.keys("111111*"))[-2:] == [lcd(2), lcd(3)]  # 1 of 5 again, not locked
    assert commands(waiting.keys("123456*"))[-1] == (Action.OPEN_SERVO, 0)


def test_staff_may_unlock_sooner(waiting):
    waiting.keys("111111*" * 5)
    outcome = waiting.do("unlock_keypad")
    assert outcome.error is None and audit_events(outcome) == ["keypad_unlocked"]
    assert outcome.records[0].data["actor"] == "infirmier"
    assert not waiting.m.status()["keypad_locked"]
    assert waiting.do("unlock_keypad").error == "unlock_keypad refused: the keypad is not locked"


def test_the_lockout_figures_come_from_the_config():
    r = Robot(MissionConfig(keypad_attempts=2, keypad_lockout_s=30)).to_state(S.WAITING_DELIVERY)
    r.keys("111111*111111*")
    assert r.m.status()["keypad_locked"]
    assert r.m.tick(r.now + 30)
    assert not r.m.status()["keypad_locked"]


def test_a_patient_of_another_room_cannot_type_here(waiting):
    refused = waiting.keys("1", actor=PATIENT_25)
    assert refused.error == "keypad refused: the robot is delivering to another room"
    assert waiting.keys("1", actor=PATIENT_24).error is None


def test_keys_after_the_code_was_accepted_are_refused(waiting):
    waiting.keys("123456*")
    assert "already accepted" in waiting.keys("1").error


@pytest.mark.parametrize("raw", ["E", "**", "", None, 10, -1, True, 1.0])
def test_an_invalid_key_is_refused_naming_the_field(waiting, raw):
    outcome = waiting.do("keypad", key=raw)
    assert outcome.error == f"keypad: field 'key' must be one of 0-9, A-D, * or #, got {raw!r}"
    assert actions(outcome) == ["error"]


def test_keys_are_accepted_as_digits_or_lowercase_letters():
    assert [parse_key(k) for k in (0, 9, "a", "d", "*", "#", "5")] == ["0", "9", "A", "D", "*", "#", "5"]


def test_the_keypad_on_its_own():
    keypad = Keypad("004200", attempts=3, lockout_s=10.0)
    presses = [keypad.press(key, 0.0).press for key in "0042*0#004200*"]
    assert presses[:5] == [Press.TYPED] * 4 + [Press.WRONG]
    assert presses[6] is Press.CLEARED and presses[-1] is Press.RIGHT
    assert keypad.failures == 1
