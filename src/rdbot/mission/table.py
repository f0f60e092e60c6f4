"""The mission's transition table (SPEC §4 with R.D's additions): state × trigger → next state, effects.

This table is the only place that says how the mission state changes; `MissionMachine` looks a
row up and applies it. docs/missions.md ("States") shows the same rows, and
tests/mission/test_mission_table.py checks the two against each other row for row.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass

from rdbot.mission.model import MissionState
from rdbot.protocol import LcdMessage

_S = MissionState


class Trigger(enum.StrEnum):
    """What can move the mission: a request, a robot fact, or time (the input handlers name it)."""

    ORDER_STARTS = "order_starts"  # a new order while idle, or the next queued one once idle
    KITCHEN_MARKER = "kitchen_marker"
    KITCHEN_LOADED = "kitchen_loaded"  # staff confirm, with the tray button at 1
    ROOM_MARKER = "room_marker"  # any of the room's doors
    RIGHT_CODE = "right_code"  # the right code, then `*`
    TRAY_TAKEN = "tray_taken"  # event 2, or the tray leaving the button after the right code
    HOME_REACHED = "home_reached"  # a home marker, or a cancel while waiting at a kitchen that is home
    HOME_REACHED_BATTERY_LOW = "home_reached_battery_low"
    BATTERY_LOW = "battery_low"  # below battery_low_pct
    BATTERY_CHARGED = "battery_charged"  # at or above battery_charged_pct
    BATTERY_CRITICAL = "battery_critical"  # below battery_critical_pct: the order fails
    LEG_TIMEOUT = "leg_timeout"  # leg_timeout_s since setting off on this leg
    CANCEL = "cancel"  # staff cancel the current order
    TRAY_MISSING = "tray_missing"  # a loaded order's tray is absent at the first reading after a restart
    TRAY_LOST = "tray_lost"  # at the door, the tray left without the right code and the hatch opening


class Effect(enum.StrEnum):
    """What a transition does beside changing the state, in the row's order."""

    LCD_READY = "lcd_ready"  # LCD_MSG 4
    LCD_ENTER_CODE = "lcd_enter_code"  # LCD_MSG 3
    LCD_CODE_OK = "lcd_code_ok"  # LCD_MSG 1
    LCD_BATTERY_LOW = "lcd_battery_low"  # LCD_MSG 7
    UNLOCK_CODE = "unlock_code"  # UNLOCK(the current order's code): the base enters delivery mode
    OPEN_SERVO = "open_servo"
    CLOSE_SERVO = "close_servo"
    KEYPAD = "keypad"  # a fresh keypad for the current order's code; the door's reassert timer starts
    START_LEG = "start_leg"  # the leg's timeout timer starts now
    START_NEXT = "start_next"  # the next queued order starts, if any


LCD_OF: Mapping[Effect, LcdMessage] = {  # the LCD_MSG an effect sends (the ids are the wire's)
    Effect.LCD_READY: LcdMessage.READY,
    Effect.LCD_ENTER_CODE: LcdMessage.ENTER_CODE,
    Effect.LCD_CODE_OK: LcdMessage.CODE_OK,
    Effect.LCD_BATTERY_LOW: LcdMessage.BATTERY_LOW,
}


@dataclass(frozen=True, slots=True)
class Transition:
    """One row's right-hand side."""

    to: MissionState
    effects: tuple[Effect, ...] = ()


class IllegalTrigger(ValueError):
    """A trigger the table has no row for in the current state (a bug in an input handler)."""

    def __init__(self, state: MissionState, trigger: Trigger) -> None:
        super().__init__(f"the mission table has no row for trigger {trigger} in state {state}")
        self.state = state
        self.trigger = trigger


_E = Effect
_T = Trigger
_HOMEWARD = (_E.START_LEG,)

TRANSITIONS: Mapping[tuple[MissionState, Trigger], Transition] = {
    (_S.MISSION_IDLE, _T.ORDER_STARTS): Transition(_S.GOING_TO_KITCHEN, (_E.START_LEG,)),
    (_S.GOING_TO_KITCHEN, _T.KITCHEN_MARKER): Transition(_S.WAITING_LOADING, (_E.LCD_READY,)),
    (_S.WAITING_LOADING, _T.KITCHEN_LOADED): Transition(_S.GOING_TO_ROOM, (_E.CLOSE_SERVO, _E.START_LEG)),
    (_S.GOING_TO_ROOM, _T.ROOM_MARKER): Transition(
        _S.WAITING_DELIVERY, (_E.KEYPAD, _E.UNLOCK_CODE, _E.LCD_ENTER_CODE)
    ),
    (_S.WAITING_DELIVERY, _T.RIGHT_CODE): Transition(_S.WAITING_DELIVERY, (_E.LCD_CODE_OK, _E.OPEN_SERVO)),
    (_S.WAITING_DELIVERY, _T.TRAY_TAKEN): Transition(_S.RETURNING_HOME, (_E.CLOSE_SERVO, _E.START_LEG)),
    (_S.RETURNING_HOME, _T.HOME_REACHED): Transition(_S.MISSION_IDLE, (_E.LCD_READY, _E.START_NEXT)),
    (_S.RETURNING_HOME, _T.HOME_REACHED_BATTERY_LOW): Transition(_S.NEEDS_CHARGE, (_E.LCD_BATTERY_LOW,)),
    (_S.MISSION_IDLE, _T.BATTERY_LOW): Transition(_S.NEEDS_CHARGE, (_E.LCD_BATTERY_LOW,)),
    (_S.NEEDS_CHARGE, _T.BATTERY_CHARGED): Transition(_S.MISSION_IDLE, (_E.LCD_READY, _E.START_NEXT)),
    (_S.GOING_TO_KITCHEN, _T.BATTERY_CRITICAL): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.GOING_TO_ROOM, _T.BATTERY_CRITICAL): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.GOING_TO_KITCHEN, _T.LEG_TIMEOUT): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.GOING_TO_ROOM, _T.LEG_TIMEOUT): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.RETURNING_HOME, _T.LEG_TIMEOUT): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.GOING_TO_KITCHEN, _T.CANCEL): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.WAITING_LOADING, _T.CANCEL): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.GOING_TO_ROOM, _T.CANCEL): Transition(_S.RETURNING_HOME, _HOMEWARD),
    (_S.WAITING_DELIVERY, _T.CANCEL): Transition(
        _S.RETURNING_HOME, (_E.CLOSE_SERVO, _E.LCD_READY, _E.START_LEG)
    ),
    (_S.GOING_TO_ROOM, _T.TRAY_MISSING): Transition(_S.HELD, (_E.CLOSE_SERVO,)),
    (_S.WAITING_DELIVERY, _T.TRAY_MISSING): Transition(_S.HELD, (_E.CLOSE_SERVO, _E.LCD_READY)),
    (_S.WAITING_DELIVERY, _T.TRAY_LOST): Transition(_S.HELD, (_E.CLOSE_SERVO, _E.LCD_READY)),
    (_S.HELD, _T.KITCHEN_LOADED): Transition(_S.GOING_TO_ROOM, (_E.CLOSE_SERVO, _E.START_LEG)),
    (_S.HELD, _T.CANCEL): Transition(_S.RETURNING_HOME, _HOMEWARD),
}


def transition(state: MissionState, trigger: Trigger) -> Transition:
    """The row for `trigger` in `state`; `IllegalTrigger` when the table has none."""
    try:
        return TRANSITIONS[state, trigger]
    except KeyError:
        raise IllegalTrigger(state, trigger) from None


def allows(state: MissionState, trigger: Trigger) -> bool:
    """Whether the table has a row for `trigger` in `state`."""
    return (state, trigger) in TRANSITIONS
