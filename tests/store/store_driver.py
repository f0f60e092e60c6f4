"""A brain in miniature for the crash test: resume from the store, deliver orders, print each commit.

Usage: python store_driver.py STORE_FILE ORDERS [paced]. Each committed outcome that had records
prints one JSON line {"audit": [ids]} after `Store.apply` returned; the last line is "done".
"paced": after each line, wait for a line on stdin before going on. Killing it at any point and
starting it again must finish the same deliveries with no row lost or duplicated.
"""

from __future__ import annotations

import json
import sys

from rdbot.mission import MissionMachine, MissionState, Outcome
from rdbot.store import Store
from rdbot.vocab import SYSTEM, Actor, Request, Role

ROOMS = {"F-024": 24, "F-025": 25}
STAFF = Actor(Role.STAFF, "admin")
S = MissionState


def main(path: str, total: int, paced: bool) -> None:
    store = Store(path)
    machine = MissionMachine(ROOMS)
    now = 0.0

    def commit(outcome: Outcome) -> None:
        if not outcome.records:
            return
        store.apply(outcome.records)
        print(json.dumps({"audit": [r.data["id"] for r in outcome.records if r.kind == "audit"]}), flush=True)
        if paced:
            sys.stdin.readline()

    def ask(action: str, **fields: object) -> None:
        commit(machine.request(Request(action, STAFF, fields), now))

    commit(machine.restore(store.restore(), now))
    while True:
        now += 1.0
        state, order = machine.state, machine.current_order
        commit(machine.tray(state in (S.WAITING_LOADING, S.GOING_TO_ROOM, S.WAITING_DELIVERY), now))
        if state is S.MISSION_IDLE:
            made = len(machine.saved().known_ids)
            if made >= total:
                break
            for n in range(made, min(made + 2, total)):  # the second one waits in the queue
                ask("new_order", order={"id": f"O{n}", "room": "F-024" if n % 2 else "F-025"})
        elif state in (S.GOING_TO_KITCHEN, S.RETURNING_HOME):
            commit(machine.arrived(29, now))
        elif state is S.WAITING_LOADING:
            ask("kitchen_loaded")
        elif state is S.GOING_TO_ROOM:
            commit(machine.arrived(ROOMS[order.room], now))
        elif state is S.WAITING_DELIVERY:
            for key in order.code + "*":
                commit(machine.request(Request("keypad", SYSTEM, {"key": key}), now))
            commit(machine.tray(False, now))
            commit(machine.hatch_opened(now))
    print("done", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), sys.argv[3:] == ["paced"])
