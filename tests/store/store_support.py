"""A store in a real file, and a mission machine writing into it the way the brain's shell does."""

from __future__ import annotations

import itertools

from rdbot.mission import MissionMachine, MissionState, Outcome
from rdbot.store import Store
from rdbot.vocab import Actor, Request, Role

ROOMS = {"F-024": 24, "F-025": 25}
STAFF = Actor(Role.STAFF, "admin")
S = MissionState


class Shell:
    """Persist each outcome's records before anything else, as the brain's shell must."""

    def __init__(self, store: Store, machine: MissionMachine | None = None) -> None:
        self.store = store
        codes = (f"{n:06d}" for n in itertools.count(123456, 111111))
        self.m = machine or MissionMachine(ROOMS, code_source=codes.__next__)
        self.now = 0.0
        self.outcomes: list[Outcome] = []

    def __call__(self, outcome: Outcome) -> Outcome:
        self.store.apply(outcome.records)
        self.outcomes.append(outcome)
        return outcome

    def do(self, action: str, **fields: object) -> Outcome:
        self.now += 1.0
        return self(self.m.request(Request(action, STAFF, fields), self.now))

    def order(self, order_id: str, room: str = "F-024") -> Outcome:
        return self.do("new_order", order={"id": order_id, "room": room})

    def step(self) -> None:
        """One move of a delivery along the SPEC §4 table, whatever the state."""
        m, now = self.m, self.now + 1.0
        self.now = now
        if m.state is S.GOING_TO_KITCHEN:
            self(m.arrived(29, now))
        elif m.state is S.WAITING_LOADING:
            self(m.tray(True, now))
            self.do("kitchen_loaded")
        elif m.state is S.GOING_TO_ROOM:
            self(m.arrived(ROOMS[m.current_order.room], now))
        elif m.state is S.WAITING_DELIVERY:
            for key in m.current_order.code + "*":
                self.do("keypad", key=key)
            self(m.tray(False, now))
            self(m.hatch_opened(now))
        elif m.state is S.RETURNING_HOME:
            self(m.arrived(29, now))
