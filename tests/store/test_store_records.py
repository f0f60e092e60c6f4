"""The store in a real file: orders and audit round trip, replays change nothing, bad files are named."""

from __future__ import annotations

import sqlite3
import stat
from datetime import datetime

import pytest
from store_support import S, Shell

from rdbot.mission import OrderStatus
from rdbot.store import SCHEMA_VERSION, Store, StoreError
from rdbot.vocab import Record


def _deliver(shell: Shell, order_id: str = "A1", room: str = "F-024") -> None:
    shell.order(order_id, room)
    while shell.m.state is not S.MISSION_IDLE:
        shell.step()


def test_a_delivered_order_keeps_its_whole_lifecycle_and_no_code(shell, store):
    _deliver(shell)
    (stored,) = store.orders()
    order = stored.order
    assert (order.id, order.room, order.status) == ("A1", "F-024", OrderStatus.DELIVERED)
    assert (order.created_by, order.loaded_by, order.opened_by) == ("admin", "admin", "admin")
    assert order.code is None
    events = [(e.event, e.actor) for e in store.audit(order_id="A1")]
    assert events == [
        ("created", "admin"),
        ("started", "robot"),
        ("arrived", "robot"),
        ("loaded", "admin"),
        ("arrived", "robot"),
        ("code_attempt", "admin"),
        ("hatch_opened", "robot"),
        ("tray_removed", "robot"),
        ("delivered", "robot"),
    ]
    assert store.audit()[-1].detail == "home (marker 29)"


def test_every_row_has_a_wall_clock_time_in_utc(shell, store):
    _deliver(shell)
    (stored,) = store.orders()
    times = [stored.created_at, stored.updated_at, *(e.recorded_at for e in store.audit())]
    parsed = [datetime.fromisoformat(t) for t in times]
    assert all(t.utcoffset().total_seconds() == 0 for t in parsed)
    assert parsed[0] < parsed[1]  # created, then changed
    recorded = parsed[2:]
    assert recorded == sorted(recorded)


def test_an_open_order_keeps_its_code_for_after_a_restart(shell, store):
    shell.order("A1")
    assert store.order("A1").order.code == "123456"
    assert store.order("nope") is None


def test_replaying_records_changes_nothing(shell, store):
    _deliver(shell)
    _deliver(shell, "A2", "F-025")
    orders, audit = store.orders(), store.audit(limit=1000)
    for outcome in shell.outcomes:
        store.apply(outcome.records)
    for outcome in shell.outcomes:
        store.apply(outcome.records)
    assert [s.order for s in store.orders()] == [s.order for s in orders]
    assert [(e.seq, e.id) for e in store.audit(limit=1000)] == [(e.seq, e.id) for e in audit]


def test_orders_by_room_and_audit_by_order_and_limit(shell, store):
    _deliver(shell, "A1", "F-024")
    _deliver(shell, "B1", "F-025")
    assert [s.order.id for s in store.orders(room="F-025")] == ["B1"]
    assert {e.order_id for e in store.audit(order_id="B1")} == {"B1"}
    latest = store.audit(limit=3)
    assert len(latest) == 3 and latest == store.audit(limit=1000)[-3:]
    with pytest.raises(ValueError, match="audit limit must be a whole number >= 1, got 0"):
        store.audit(limit=0)


def test_restore_gives_back_what_the_machine_would_save(shell, store):
    shell.order("A1")
    shell.order("A2", "F-025")
    shell.step()
    shell.step()
    assert shell.m.state is S.GOING_TO_ROOM
    assert store.restore() == shell.m.saved()


def test_a_fresh_store_restores_an_idle_robot(store):
    saved = store.restore()
    assert saved.state is S.MISSION_IDLE and saved.current is None and saved.queue == ()


def test_a_batch_with_one_bad_record_writes_nothing(shell, store):
    shell.order("A1")
    before = (store.orders(), store.audit())
    good = Record("audit", {"id": "x-1", "event": "alert", "actor": "robot", "detail": "hi"}, 1.0)
    for bad in [
        Record("audit", {"event": "alert"}, 1.0),
        Record("order", {"id": "A9", "room": "F-024", "status": "lost", "created_by": "admin"}, 1.0),
        Record("mission", {"order_id": None}, 1.0),
        Record("memo", {"text": "hello"}, 1.0),
    ]:
        with pytest.raises(ValueError):
            store.apply([good, bad])
    assert (store.orders(), store.audit()) == before


def test_unknown_record_kinds_are_named(store):
    expected = "record kind must be 'order', 'audit', 'mission' or 'pose', got 'memo'"
    with pytest.raises(ValueError, match=expected):
        store.apply([Record("memo", {}, 0.0)])


def test_the_file_is_for_its_owner_only_and_uses_wal(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path):
        pass
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    assert db.execute("SELECT version FROM schema_version").fetchall() == [(SCHEMA_VERSION,)]


def test_a_store_reopens_with_its_data(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path) as first:
        shell = Shell(first)
        shell.order("A1")
    with Store(path) as again:
        assert [s.order.id for s in again.orders()] == ["A1"]
        assert again.restore().state is S.GOING_TO_KITCHEN


def test_a_corrupt_file_is_named_in_the_error(tmp_path):
    path = tmp_path / "notes.db"
    path.write_bytes(b"these are not the tables you are looking for" * 100)
    with pytest.raises(StoreError, match=f"{path} is not an R.D store .*file is not a database"):
        Store(path)


def test_a_foreign_database_is_named_in_the_error(tmp_path):
    path = tmp_path / "other.db"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE patients (name TEXT)")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match=f"{path} is an SQLite database of something else .tables: patients"):
        Store(path)


def test_a_newer_schema_is_refused(tmp_path):
    path = tmp_path / "rdbot.db"
    Store(path).close()
    db = sqlite3.connect(path)
    db.execute("UPDATE schema_version SET version = 99")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="has store schema version \\[99\\]; this R.D reads version 1"):
        Store(path)


def test_a_missing_folder_is_named(tmp_path):
    with pytest.raises(StoreError, match="folder .*nowhere does not exist"):
        Store(tmp_path / "nowhere" / "rdbot.db")


def test_a_store_written_outside_apply_is_refused_on_restore(shell, store, tmp_path):
    shell.order("A1")
    db = sqlite3.connect(store.path)
    db.execute("DELETE FROM mission")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="cannot resume from store .*disagrees with the orders in flight"):
        store.restore()


def test_two_stores_on_one_file_see_each_others_writes(shell, store):
    with Store(store.path) as reader:
        shell.order("A1")
        assert [s.order.id for s in reader.orders()] == ["A1"]


def test_a_simulation_store_skips_the_fsync_and_the_robots_stays_durable(tmp_path):
    import sqlite3

    from rdbot.store import Store

    path = tmp_path / "sim.sqlite"
    with Store(path, durable=False) as store:
        assert store._db.execute("PRAGMA synchronous").fetchone()[0] == 0  # OFF
    with Store(path) as store:
        assert store._db.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL, the robot's default
    assert sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0] == "wal"
