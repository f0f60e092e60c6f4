"""The SQLite store: orders with their whole lifecycle, the audit trail, the mission and pose to resume."""

from __future__ import annotations

import json
import math
import os
import sqlite3
import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from datetime import UTC, datetime
from pathlib import Path
from types import TracebackType
from typing import Any

from rdbot.locate import SavedPose
from rdbot.mission import Order, SavedMission
from rdbot.vocab import Record

SCHEMA_VERSION = 1
POSE_FSYNC_S = 10.0  # a durable store fsyncs pose-only commits at most this far apart (see Store)
ORDER_COLUMNS = tuple(f.name for f in fields(Order))
AUDIT_COLUMNS = ("id", "event", "order_id", "actor", "role", "detail")

_SCHEMA = f"""
CREATE TABLE schema_version (version INTEGER NOT NULL);
CREATE TABLE orders (
    seq INTEGER PRIMARY KEY,
    {", ".join(f"{name} TEXT" for name in ORDER_COLUMNS)},
    created_at TEXT NOT NULL,
    updated_at TEXT NOT NULL
);
CREATE UNIQUE INDEX orders_id ON orders (id);
CREATE TABLE audit (
    seq INTEGER PRIMARY KEY,
    {", ".join(f"{name} TEXT" for name in AUDIT_COLUMNS)},
    brain_time REAL NOT NULL,
    recorded_at TEXT NOT NULL
);
CREATE UNIQUE INDEX audit_id ON audit (id);
CREATE INDEX audit_order ON audit (order_id);
CREATE TABLE mission (one INTEGER PRIMARY KEY CHECK (one = 1), data TEXT NOT NULL, updated_at TEXT NOT NULL);
INSERT INTO schema_version VALUES ({SCHEMA_VERSION});
"""
POSE_COLUMNS = ("x", "y", "theta", "position_m", "heading")
POSE_COUNTERS = ("base_yaw", "base_odometer_m")  # the base's counters at the pose; NULL: unknown
# Added to version 1 stores as they are opened (a store written before it simply has no pose yet),
# and the counters' columns to a pose table written before them (its row loads with them NULL).
_POSE_TABLE = f"""
CREATE TABLE IF NOT EXISTS pose (
    one INTEGER PRIMARY KEY CHECK (one = 1),
    {", ".join(f"{name} REAL NOT NULL" for name in POSE_COLUMNS)},
    brain_time REAL NOT NULL,
    updated_at TEXT NOT NULL,
    {", ".join(f"{name} REAL" for name in POSE_COUNTERS)}
)
"""

_UPSERT_ORDER = (
    f"INSERT INTO orders ({', '.join(ORDER_COLUMNS)}, created_at, updated_at)"
    f" VALUES ({', '.join('?' for _ in ORDER_COLUMNS)}, ?, ?)"
    f" ON CONFLICT (id) DO UPDATE SET {', '.join(f'{c} = excluded.{c}' for c in ORDER_COLUMNS[1:])},"
    " updated_at = excluded.updated_at"
)
_INSERT_AUDIT = (
    f"INSERT OR IGNORE INTO audit ({', '.join(AUDIT_COLUMNS)}, brain_time, recorded_at)"
    f" VALUES ({', '.join('?' for _ in AUDIT_COLUMNS)}, ?, ?)"
)
_PUT_MISSION = "INSERT OR REPLACE INTO mission (one, data, updated_at) VALUES (1, ?, ?)"
_PUT_POSE = (
    f"INSERT OR REPLACE INTO pose (one, {', '.join(POSE_COLUMNS)}, brain_time, updated_at,"
    f" {', '.join(POSE_COUNTERS)}) VALUES (1, {', '.join('?' for _ in POSE_COLUMNS)}, ?, ?,"
    f" {', '.join('?' for _ in POSE_COUNTERS)})"
)


class StoreError(Exception):
    """The store's file cannot be used, or a record cannot be stored; the message names the file."""


@dataclass(frozen=True, slots=True)
class StoredOrder:
    """An order as stored, with wall-clock times (ISO 8601 UTC) of its creation and last change."""

    order: Order
    created_at: str
    updated_at: str


@dataclass(frozen=True, slots=True)
class AuditEntry:
    """One row of the audit trail; `brain_time` is the brain's clock, `recorded_at` the wall clock."""

    seq: int
    id: str
    event: str
    order_id: str | None
    actor: str
    role: str | None
    detail: str
    brain_time: float
    recorded_at: str


def utc_now() -> str:
    """The wall-clock time as ISO 8601 UTC, to the microsecond."""
    return datetime.now(UTC).isoformat(timespec="microseconds")


class Store:
    """One SQLite file (WAL, synchronous=FULL); safe to share between threads of one process.

    Several processes may open the same file (the brain writes, a dashboard reads).
    `durable=False` skips the fsync of each commit (synchronous=OFF): for the lock-step
    simulation, whose "crashes" are a new brain in the same process - the data stays in the
    file, only a power cut could lose it. The robot's shells always keep it durable.

    Durable: every commit holding an order, audit or mission record is fsynced before `apply`
    returns (persist before ack). A commit of pose records only (the estimate, a forecast for a
    restart, replaced once a second while driving and acknowledged to nobody) is written
    to the WAL at once, so a brain that crashes, hangs or is killed leaves its successor the
    latest (the operating system holds it), but fsynced only if `POSE_FSYNC_S` of brain time
    (the records' `at`) has passed since the last fsync; otherwise the next fsync (WAL order)
    makes it durable with what follows. A power cut loses at most that much of the pose's
    history, never a state change. Why not every save: an fsync costs about 160 us of CPU and
    4 ms of waiting on the development machine, about a fifth of the brain's CPU (docs/missions.md).
    """

    def __init__(self, path: str | os.PathLike[str], *, durable: bool = True) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._durable = durable
        self._sync = "FULL" if durable else "OFF"  # the connection's synchronous setting now
        self._synced_at = -math.inf  # brain time (`Record.at`) of the last fsynced commit
        if not self.path.parent.is_dir():
            raise StoreError(f"cannot open store {self.path}: folder {self.path.parent} does not exist")
        if not self.path.exists():
            os.close(os.open(self.path, os.O_CREAT | os.O_WRONLY, 0o600))  # codes live here: owner only
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open store {self.path}: {exc}") from exc
        try:
            self._db.execute("PRAGMA busy_timeout = 5000")
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute(f"PRAGMA synchronous = {self._sync}")
            self._check_schema()
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise StoreError(
                f"{self.path} is not an R.D store (SQLite says: {exc}); give the store its own file"
            ) from exc
        except StoreError:
            self._db.close()
            raise

    def _check_schema(self) -> None:
        tables = {row[0] for row in self._db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not tables:
            self._db.executescript(f"BEGIN IMMEDIATE; {_SCHEMA} {_POSE_TABLE}; COMMIT;")
            return
        if "schema_version" not in tables:
            raise StoreError(
                f"{self.path} is an SQLite database of something else (tables: {', '.join(sorted(tables))});"
                " give the store its own file"
            )
        versions = [row[0] for row in self._db.execute("SELECT version FROM schema_version")]
        if versions != [SCHEMA_VERSION]:
            raise StoreError(
                f"{self.path} has store schema version {versions}; this R.D reads version {SCHEMA_VERSION}"
            )
        if "pose" not in tables:
            self._db.execute(_POSE_TABLE)
            return
        if self._missing_counters():  # checked again under the write lock: another process may open it too
            self._db.execute("BEGIN IMMEDIATE")
            for name in self._missing_counters():
                self._db.execute(f"ALTER TABLE pose ADD COLUMN {name} REAL")
            self._db.execute("COMMIT")

    def _missing_counters(self) -> list[str]:
        """The counters' columns a pose table written before them lacks."""
        columns = {row[1] for row in self._db.execute("PRAGMA table_info(pose)")}
        return [name for name in POSE_COUNTERS if name not in columns]

    # ------------------------------------------------------------------ writing

    def apply(self, records: Iterable[Record]) -> None:
        """Persist records in one transaction: all of them or, on any error, none. Replays change nothing."""
        records = tuple(records)
        if not records:
            return
        stamp = utc_now()
        rows = [_row(record, stamp) for record in records]
        with self._lock:
            at = max(float(r.at) for r in records)  # the brain's clock: the same cadence in a simulation
            relaxed = all(r.kind == "pose" for r in records) and 0.0 <= at - self._synced_at < POSE_FSYNC_S
            try:
                self._set_sync("NORMAL" if relaxed and self._durable else "FULL" if self._durable else "OFF")
                if len(rows) == 1:  # one statement commits on its own, as atomically
                    self._db.execute(*rows[0])
                else:
                    self._db.execute("BEGIN IMMEDIATE")
                    for sql, values in rows:
                        self._db.execute(sql, values)
                    self._db.execute("COMMIT")
            except sqlite3.Error as exc:
                if self._db.in_transaction:
                    self._db.execute("ROLLBACK")
                raise StoreError(f"cannot write to store {self.path}: {exc}") from exc
            if not relaxed:
                self._synced_at = at

    def _set_sync(self, mode: str) -> None:
        """Fsync the next commits (FULL, NORMAL: WAL commits unsynced, OFF); a pragma only on a change."""
        if mode != self._sync:
            self._db.execute(f"PRAGMA synchronous = {mode}")
            self._sync = mode

    # ------------------------------------------------------------------ reading

    def orders(self, room: str | None = None) -> tuple[StoredOrder, ...]:
        """Every order (or one room's), oldest first."""
        where, args = ("WHERE room = ?", (room,)) if room is not None else ("", ())
        return tuple(_stored(row) for row in self._query(f"{_SELECT_ORDERS} {where} ORDER BY seq", args))

    def order(self, order_id: str) -> StoredOrder | None:
        """One order by id, or None."""
        rows = self._query(f"{_SELECT_ORDERS} WHERE id = ?", (order_id,))
        return _stored(rows[0]) if rows else None

    def audit(self, order_id: str | None = None, limit: int = 100) -> tuple[AuditEntry, ...]:
        """The latest `limit` audit rows (or one order's), oldest first."""
        if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
            raise ValueError(f"audit limit must be a whole number >= 1, got {limit!r}")
        where, args = ("WHERE order_id = ?", (order_id,)) if order_id is not None else ("", ())
        sql = f"SELECT seq, {', '.join(AUDIT_COLUMNS)}, brain_time, recorded_at FROM audit {where}"
        rows = self._query(f"{sql} ORDER BY seq DESC LIMIT ?", (*args, limit))
        return tuple(AuditEntry(*row) for row in reversed(rows))

    def restore(self) -> SavedMission:
        """What `MissionMachine.restore` takes: the saved mission, its current order and the queue."""
        rows = self._query("SELECT data FROM mission", ())
        try:
            mission = json.loads(rows[0][0]) if rows else None
            return SavedMission.from_rows(mission, (stored.order for stored in self.orders()))
        except ValueError as exc:
            raise StoreError(f"cannot resume from store {self.path}: {exc}") from exc

    def restore_pose(self) -> SavedPose | None:
        """The last pose estimate a brain saved (only the latest is kept), or None if there is none."""
        names = (*POSE_COLUMNS, *POSE_COUNTERS)
        rows = self._query(f"SELECT {', '.join(names)} FROM pose", ())
        if not rows:
            return None
        try:
            return SavedPose.from_data(dict(zip(names, rows[0], strict=True)))
        except ValueError as exc:
            raise StoreError(
                f"cannot resume the pose from store {self.path}: {exc}; remove the row"
                f" (sqlite3 {self.path} 'DELETE FROM pose') and the brain starts from the home marker"
            ) from exc

    def _query(self, sql: str, args: tuple[Any, ...]) -> list[tuple[Any, ...]]:
        with self._lock:
            return self._db.execute(sql, args).fetchall()

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Close the file; the store cannot be used afterwards."""
        with self._lock:
            self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


_SELECT_ORDERS = f"SELECT {', '.join(ORDER_COLUMNS)}, created_at, updated_at FROM orders"


def _stored(row: tuple[Any, ...]) -> StoredOrder:
    count = len(ORDER_COLUMNS)
    return StoredOrder(Order.from_row(dict(zip(ORDER_COLUMNS, row[:count], strict=True))), *row[count:])


def _row(record: Record, stamp: str) -> tuple[str, tuple[Any, ...]]:
    """The statement and values that store `record`; a malformed record is refused before any write."""
    data = record.data
    if record.kind == "order":
        order = Order.from_row(_mapping(record))
        row = order.as_row()
        return _UPSERT_ORDER, (*(_text(row[c]) for c in ORDER_COLUMNS), stamp, stamp)
    if record.kind == "audit":
        missing = {"id", "event", "actor"} - set(_mapping(record))
        if missing:
            raise ValueError(f"an audit record needs {sorted(missing)}; got keys {sorted(data)}")
        values = (*(_text(data.get(c)) for c in AUDIT_COLUMNS[:-1]), str(data.get("detail") or ""))
        return _INSERT_AUDIT, (*values, float(record.at), stamp)
    if record.kind == "mission":
        if "state" not in _mapping(record):
            raise ValueError(f"a mission record needs 'state'; got keys {sorted(data)}")
        return _PUT_MISSION, (json.dumps(dict(data), sort_keys=True), stamp)
    if record.kind == "pose":
        saved = SavedPose.from_data(_mapping(record)).as_data()  # normalised, or refused naming the field
        return _PUT_POSE, (*(saved[c] for c in POSE_COLUMNS), float(record.at), stamp,
                           *(saved[c] for c in POSE_COUNTERS))
    raise ValueError(f"record kind must be 'order', 'audit', 'mission' or 'pose', got {record.kind!r}")


def _mapping(record: Record) -> Mapping[str, Any]:
    if not isinstance(record.data, Mapping):
        raise ValueError(f"a {record.kind} record's data must be a mapping, got {type(record.data).__name__}")
    return record.data


def _text(value: Any) -> str | None:
    return None if value is None else str(value)
