"""Hatch, unlock and LCD commands are repeated, latest of a group only, and cancelled once done."""

from rdbot.brain.repeats import Repeater
from rdbot.protocol import Action, Command

OPEN = Command(Action.OPEN_SERVO)
CLOSE = Command(Action.CLOSE_SERVO)
UNLOCK = Command(Action.UNLOCK, 123456)


def test_a_command_goes_out_three_times_in_all():
    repeats = Repeater(3)
    repeats.sent(OPEN)
    assert [repeats.due(), repeats.due(), repeats.due()] == [[OPEN], [OPEN], []]


def test_a_newer_command_of_the_group_replaces_the_older_ones_repeats():
    repeats = Repeater(3)
    repeats.sent(Command(Action.LCD_MSG, 101))
    repeats.sent(Command(Action.LCD_MSG, 102))
    repeats.sent(OPEN)
    repeats.sent(CLOSE)
    assert repeats.due() == [CLOSE, Command(Action.LCD_MSG, 102)]
    repeats.sent(UNLOCK)
    assert repeats.due() == [UNLOCK, CLOSE, Command(Action.LCD_MSG, 102)]  # the LCD's latest text last
    repeats.sent(Command(Action.LCD_MSG, 3))
    assert repeats.due() == [UNLOCK, Command(Action.LCD_MSG, 3)]


def test_cancelled_repeats_never_go_out_and_motion_is_never_repeated():
    repeats = Repeater(3)
    repeats.sent(UNLOCK)
    repeats.sent(OPEN)
    repeats.sent(Command(Action.STOP))
    repeats.cancel(Action.OPEN_SERVO, Action.UNLOCK)
    assert repeats.due() == []
    once = Repeater(1)
    once.sent(OPEN)
    assert once.due() == []
