"""Delivery mode, the hatch servo and the LCD: what a patient and a nurse see at the robot."""

from __future__ import annotations

import pytest

from rdbot.base import LCD_MESSAGES, BaseMode
from rdbot.protocol import Action, Event


def lcd(rig) -> tuple[str, str]:
    return tuple(line.rstrip() for line in rig.outputs.lcd)


def test_default_lcd_is_ready_and_waiting_in_two_16_char_lines(rig):
    rig.tick()
    assert rig.outputs.lcd == ("Robot pret      ", "En attente...   ")


@pytest.mark.parametrize("message_id", sorted(LCD_MESSAGES))
def test_lcd_messages_by_id(rig, message_id):
    rig.send(Action.LCD_MSG, message_id)
    rig.tick()
    assert lcd(rig) == LCD_MESSAGES[message_id]
    assert all(len(line) == 16 for line in rig.outputs.lcd)


def test_lcd_message_table_matches_the_spec():
    assert [LCD_MESSAGES[i][0] for i in range(1, 8)] == [
        "Code OK!", "Code faux!", "Entrez le code", "Robot pret", "Bon appetit !", "Obstacle !",
        "Batterie faible",
    ]
    assert LCD_MESSAGES[4][1] == "En attente..."


@pytest.mark.parametrize("stars", range(7))
def test_lcd_code_stars(rig, stars):
    rig.send(Action.LCD_MSG, 100 + stars)
    rig.tick()
    assert rig.outputs.lcd == ("Entrez le code  ", ("Code: " + "*" * stars).ljust(16))


@pytest.mark.parametrize("message_id", [0, 8, 99, 107, -1])
def test_unknown_lcd_ids_are_ignored(rig, message_id):
    rig.tick()
    before = rig.outputs.lcd
    rig.send(Action.LCD_MSG, message_id)
    rig.tick()
    assert rig.outputs.lcd == before
    assert rig.controller.stats.bad_arguments == 1


def test_servo_angles_default_and_given(rig):
    rig.tick()
    assert rig.outputs.servo_deg == 0  # locked at start
    for action, arg, expected in [(Action.OPEN_SERVO, 0, 90), (Action.CLOSE_SERVO, 0, 0),
                                  (Action.OPEN_SERVO, 120, 120), (Action.CLOSE_SERVO, 10, 10)]:
        if action is Action.OPEN_SERVO:
            rig.send(Action.UNLOCK, 123456)  # CLOSE_SERVO ends delivery mode; opening needs it
        rig.send(action, arg)
        rig.tick()
        assert rig.outputs.servo_deg == expected


def test_the_hatch_opens_only_in_delivery_mode(rig):
    rig.send(Action.OPEN_SERVO)  # e.g. a garbled STOP (5 -> 7): the packet has no checksum
    rig.tick()
    assert rig.outputs.servo_deg == 0
    assert rig.controller.stats.refused == 1


def test_a_repeated_unlock_keeps_the_stars_on_the_lcd(rig):
    rig.send(Action.UNLOCK, 123456)
    rig.send(Action.LCD_MSG, 103)
    rig.tick()
    stars = rig.outputs.lcd
    rig.send(Action.UNLOCK, 123456)
    rig.tick()
    assert rig.outputs.lcd == stars
    assert rig.controller.mode is BaseMode.DELIVERY


def test_servo_angle_out_of_range_is_ignored(rig):
    rig.send(Action.OPEN_SERVO, 181)
    rig.tick()
    assert rig.outputs.servo_deg == 0
    assert rig.controller.stats.bad_arguments == 1


def test_delivery_sequence_ends_in_event_2_repeated_in_exactly_3_packets(rig):
    rig.send(Action.UNLOCK, 123456)
    rig.tick()
    assert rig.controller.mode is BaseMode.DELIVERY
    assert lcd(rig) == ("Entrez le code", "")
    rig.send(Action.LCD_MSG, 103)
    rig.run(100)
    assert lcd(rig) == ("Entrez le code", "Code: ***")
    rig.send(Action.LCD_MSG, 1)
    rig.send(Action.OPEN_SERVO, 0)
    rig.run(500)
    assert rig.outputs.servo_deg == 90
    first = len(rig.packets)
    rig.set(button=False)  # the patient takes the tray
    out = rig.tick()
    assert out.servo_deg == 0  # relocked at once
    assert lcd(rig) == ("Bon appetit !", "")
    rig.run(500)
    events = [p.event for _, p in rig.packets[first:]]
    assert events[:4] == [Event.HATCH_OPENED] * 3 + [Event.NONE]
    assert events.count(Event.HATCH_OPENED) == 3
    assert rig.controller.mode is BaseMode.STOPPED


def test_motion_is_locked_in_delivery_mode(rig):
    rig.send(Action.FWD)
    rig.run(500)
    rig.send(Action.UNLOCK, 42)
    out = rig.tick()
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    for action in (Action.FWD, Action.BACK, Action.LEFT, Action.RIGHT):
        rig.send(action, 0)
    rig.run(200)
    assert rig.wheels == (0, 0)
    assert rig.controller.stats.refused == 4


def test_close_servo_cancels_delivery_mode_and_unlocks_motion(rig):
    rig.send(Action.UNLOCK, 42)
    rig.send(Action.OPEN_SERVO)
    rig.send(Action.CLOSE_SERVO)
    rig.set(button=False)
    rig.run(500)
    assert all(p.event is Event.NONE for _, p in rig.packets)
    assert rig.controller.mode is BaseMode.STOPPED
    rig.send(Action.FWD)
    rig.run(100)
    assert rig.wheels[0] > 0


def test_a_tray_taken_outside_delivery_mode_raises_no_event(rig):
    rig.send(Action.OPEN_SERVO)
    rig.set(button=False)
    rig.run(500)
    assert rig.outputs.servo_deg == 0  # refused: not in delivery mode
    assert all(p.event is Event.NONE for _, p in rig.packets)


def test_unlock_code_out_of_range_is_ignored(rig):
    rig.send(Action.UNLOCK, 1_000_000)
    rig.tick()
    assert rig.controller.mode is BaseMode.STOPPED
    assert rig.controller.stats.bad_arguments == 1
