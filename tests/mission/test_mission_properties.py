"""Any sequence of inputs, however wrong: no crash, the rules hold, and the store can always resume."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mission_support import PATIENT_24, PATIENT_25, STAFF, Robot, S

from rdbot.mission import OrderStatus
from rdbot.store import Store
from rdbot.vocab import SYSTEM

ACTORS = st.sampled_from([STAFF, SYSTEM, PATIENT_24, PATIENT_25])
IDS = st.sampled_from(["A1", "A2", "A3", "A4", "A5", "A6", "A7", "", 7, None])
ROOMS = st.sampled_from(["F-024", "F-025", "F-034", "F-099", None])
KEYS = st.sampled_from(list("0123456789ABCD*#") + ["E", "", 12, None])

INPUTS = st.one_of(
    st.tuples(st.just("new_order"), ACTORS, IDS, ROOMS),
    st.tuples(st.just("kitchen_loaded"), ACTORS),
    st.tuples(st.just("order_cancelled"), ACTORS, IDS),
    st.tuples(st.just("keypad"), ACTORS, KEYS),
    st.tuples(st.just("right_code"), ACTORS),
    st.tuples(st.just("unlock_keypad"), ACTORS),
    st.tuples(st.just("arrived"), st.sampled_from([0, 24, 25, 29, 34, 134, 205])),
    st.tuples(st.just("reached_without_marker")),
    st.tuples(st.just("hatch_opened")),
    st.tuples(st.just("tray"), st.booleans()),
    st.tuples(st.just("battery"), st.sampled_from([None, 5, 15, 20, 50, 85, 255, 300])),
    st.tuples(st.just("tick"), st.sampled_from([0.05, 1.0, 60.0, 301.0, 601.0])),
)

EXPECTED_STATUS = {
    S.GOING_TO_KITCHEN: OrderStatus.ACTIVE,
    S.WAITING_LOADING: OrderStatus.ACTIVE,
    S.GOING_TO_ROOM: OrderStatus.LOADED,
    S.WAITING_DELIVERY: OrderStatus.LOADED,
}


def _apply(r: Robot, step: tuple):
    kind, *args = step
    m, now = r.m, r.later(0.5).now
    if kind == "new_order":
        actor, order_id, room = args
        return r.do("new_order", actor, order={"id": order_id, "room": room})
    if kind == "order_cancelled":
        return r.do("order_cancelled", args[0], id=args[1])
    if kind == "keypad":
        return r.do("keypad", args[0], key=args[1])
    if kind == "right_code":
        code = m.current_order.code if m.current_order else "000000"
        return r.keys(code + "*", actor=args[0])
    if kind in ("kitchen_loaded", "unlock_keypad"):
        return r.do(kind, args[0])
    if kind == "arrived":
        return m.arrived(args[0], now)
    if kind == "tray":
        return m.tray(args[0], now)
    if kind == "battery":
        return m.battery(args[0], now)
    if kind == "tick":
        return m.tick(r.later(args[0]).now)
    return getattr(m, kind)(now)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(INPUTS, max_size=40))
def test_no_input_sequence_breaks_the_rules(steps):
    r = Robot()
    audit_ids = set()
    with tempfile.TemporaryDirectory() as folder, Store(Path(folder) / "rdbot.db") as store:
        for step in steps:
            outcome = _apply(r, step)
            if outcome.error:
                assert not outcome.records and not outcome.base_commands
            store.apply(outcome.records)
            new_ids = [rec.data["id"] for rec in outcome.records if rec.kind == "audit"]
            assert audit_ids.isdisjoint(new_ids)
            audit_ids.update(new_ids)

            m = r.m
            assert len(m.queue) <= 5
            assert not (m.state is S.MISSION_IDLE and m.queue), "an idle robot starts the next order"
            expected = EXPECTED_STATUS.get(m.state)
            assert (m.current_order.status if m.current_order else None) == expected
            assert all(o.status is OrderStatus.QUEUED and o.code for o in m.queue)
            assert store.restore() == m.saved(), "what the store holds resumes exactly this mission"
        closed = [s.order for s in store.orders() if not s.order.status.is_open]
        assert all(order.code is None for order in closed)
