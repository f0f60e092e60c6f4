"""A robot's mission machine on a small site, driven with plain values and a hand-moved clock."""

from __future__ import annotations

import itertools
from collections.abc import Iterable

from rdbot.mission import MissionConfig, MissionMachine, MissionState, Outcome
from rdbot.protocol import Action
from rdbot.vocab import SYSTEM, Actor, Request, Role

ROOMS = {"F-024": 24, "F-025": 25, "F-034": (34, 134)}
STAFF = Actor(Role.STAFF, "infirmier")
PATIENT_24 = Actor(Role.PATIENT, "patient 24", room="F-024")
PATIENT_25 = Actor(Role.PATIENT, "patient 25", room="F-025")
S = MissionState


class Robot:
    """The machine plus a clock; codes are 123456, 234567, ... so tests can type them."""

    def __init__(self, config: MissionConfig | None = None) -> None:
        codes = (f"{n:06d}" for n in itertools.count(123456, 111111))
        self.m = MissionMachine(ROOMS, config, code_source=codes.__next__)
        self.now = 0.0

    def later(self, seconds: float) -> Robot:
        self.now += seconds
        return self

    def do(self, action: str, actor: Actor = STAFF, **fields: object) -> Outcome:
        return self.m.request(Request(action, actor, fields), self.now)

    def order(self, order_id: str = "A1", room: str = "F-024", actor: Actor = STAFF) -> Outcome:
        return self.do("new_order", actor, order={"id": order_id, "room": room})

    def keys(self, keys: Iterable[str], actor: Actor = SYSTEM) -> Outcome:
        total = Outcome()
        for key in keys:
            total += self.do("keypad", actor, key=key)
        return total

    def code(self) -> str:
        assert self.m.current_order is not None and self.m.current_order.code is not None
        return self.m.current_order.code

    def to_state(self, state: MissionState, room: str = "F-024") -> Robot:
        """Walk the real transitions until the machine is in `state`, serving order A1 if any."""
        m = self.m
        m.battery(15 if state is S.NEEDS_CHARGE else 90, self.now)
        m.tray(False, self.now)
        if state in (S.MISSION_IDLE, S.NEEDS_CHARGE):
            assert m.state is state
            return self
        self.order("A1", room)
        marker = ROOMS[room] if isinstance(ROOMS[room], int) else ROOMS[room][0]
        steps = {
            S.GOING_TO_KITCHEN: lambda: m.arrived(29, self.now),
            S.WAITING_LOADING: lambda: (m.tray(True, self.now), self.do("kitchen_loaded")),
            S.GOING_TO_ROOM: lambda: m.arrived(marker, self.now),
            S.WAITING_DELIVERY: lambda: (self.keys(self.code() + "*"), m.hatch_opened(self.now)),
        }
        if state is S.HELD:  # the hatch forced open at the door: the tray left without the code
            steps[S.WAITING_DELIVERY] = lambda: m.hatch_opened(self.now)
        while m.state is not state:
            self.later(1.0)
            steps[m.state]()
        return self


def commands(outcome: Outcome) -> list[tuple[Action, int]]:
    return [(c.action, c.arg) for c in outcome.base_commands]


def actions(outcome: Outcome) -> list[str]:
    return [m.action for m in outcome.messages]


def audit_events(outcome: Outcome) -> list[str]:
    return [r.data["event"] for r in outcome.records if r.kind == "audit"]


def lcd(message_id: int) -> tuple[Action, int]:
    return (Action.LCD_MSG, message_id)
