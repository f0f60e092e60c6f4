"""Restarting from the store in each state: the mission carries on to its delivery, the old code opens."""

from __future__ import annotations

import pytest
from store_support import ROOMS, S, Shell

from rdbot.mission import MissionMachine, MissionState, OrderStatus
from rdbot.protocol import Action
from rdbot.store import Store


@pytest.mark.parametrize("state", [s for s in MissionState if s not in (S.NEEDS_CHARGE, S.HELD)])
def test_a_restart_in_any_state_still_delivers_every_order(tmp_path, state):
    path = tmp_path / "rdbot.db"
    with Store(path) as store:
        before = Shell(store)
        before.order("A1")
        before.order("A2", "F-025")
        while before.m.state is not state:
            before.step()
    with Store(path) as store:
        after = Shell(store, MissionMachine(ROOMS))
        after(after.m.restore(store.restore(), 0.0))
        after(after.m.tray(state in (S.GOING_TO_ROOM, S.WAITING_DELIVERY), 0.0))  # the base's first reading
        assert after.m.state is state
        for _ in range(20):
            after.step()
        assert [s.order.status for s in store.orders()] == [OrderStatus.DELIVERED] * 2


def test_a_restart_at_the_door_resends_the_unlock_with_the_same_code(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path) as store:
        before = Shell(store)
        before.order("A1")
        while before.m.state is not S.WAITING_DELIVERY:
            before.step()
    with Store(path) as store:
        machine = MissionMachine(ROOMS)
        outcome = machine.restore(store.restore(), 0.0) + machine.tray(True, 0.0)
    assert outcome.base_commands[0].action is Action.UNLOCK and outcome.base_commands[0].arg == 123456


def test_charging_survives_a_restart(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path) as store:
        shell = Shell(store)
        shell(shell.m.battery(12, 0.0))
        shell.order("A1")
    with Store(path) as store:
        machine = MissionMachine(ROOMS)
        machine.restore(store.restore(), 0.0)
    assert machine.state is S.NEEDS_CHARGE and [o.id for o in machine.queue] == ["A1"]
