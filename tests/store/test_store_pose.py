"""The saved pose: the latest estimate round-trips, only one row is kept, a corrupt row is refused."""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import subprocess
import sys

import pytest

from rdbot.geometry import Pose
from rdbot.locate import SavedPose
from rdbot.store import Store, StoreError
from rdbot.store.sqlite import POSE_FSYNC_S
from rdbot.vocab import Record


def _pose(x: float, y: float, theta: float = 0.5, position_m: float = 0.3) -> Record:
    return Record("pose", SavedPose(Pose(x, y, theta), position_m, math.radians(4)).as_data(), 12.5)


def test_a_store_without_a_saved_pose_restores_none(store):
    assert store.restore_pose() is None


def test_the_saved_pose_round_trips_through_the_file(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path) as store:
        store.apply([_pose(3.25, 7.5)])
    with Store(path) as reopened:
        saved = reopened.restore_pose()
    assert saved == SavedPose(Pose(3.25, 7.5, 0.5), 0.3, math.radians(4))


def test_only_the_latest_pose_is_kept(store, tmp_path):
    store.apply([_pose(1.0, 1.0)])
    store.apply([_pose(2.0, 1.0), _pose(3.0, 1.0)])
    assert store.restore_pose().pose == Pose(3.0, 1.0, 0.5)
    rows = sqlite3.connect(tmp_path / "rdbot.db").execute("SELECT count(*) FROM pose").fetchone()
    assert rows == (1,)


def test_a_bad_pose_record_is_refused_with_the_rest_of_its_transaction(store):
    store.apply([_pose(1.0, 1.0)])
    order = Record("order", {"id": "A1", "room": "F-024", "status": "queued", "created_by": "nurse"}, 1.0)
    with pytest.raises(ValueError, match="saved pose field 'y' must be a finite number, got nan"):
        bad = {"x": 1.0, "y": math.nan, "theta": 0.0, "position_m": 0.2, "heading": 0.1}
        store.apply([order, Record("pose", bad, 2.0)])
    assert store.orders() == () and store.restore_pose().pose == Pose(1.0, 1.0, 0.5)


def test_a_corrupt_pose_row_is_refused_with_what_to_do(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path) as store:
        store.apply([_pose(1.0, 1.0)])
    db = sqlite3.connect(path)
    db.execute("UPDATE pose SET theta = 'north'")
    db.commit()
    db.close()
    with Store(path) as store, pytest.raises(StoreError) as caught:
        store.restore_pose()
    text = str(caught.value)
    assert "saved pose field 'theta' must be a finite number, got 'north'" in text
    assert "DELETE FROM pose" in text


def test_a_store_written_before_poses_were_saved_gains_the_table(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path):
        pass
    db = sqlite3.connect(path)
    db.execute("DROP TABLE pose")
    db.commit()
    db.close()
    with Store(path) as store:
        assert store.restore_pose() is None
        store.apply([_pose(2.0, 2.0)])
        assert store.restore_pose().pose == Pose(2.0, 2.0, 0.5)


def test_a_pose_saved_between_fsyncs_survives_the_brain_being_killed(tmp_path):
    """Pose-only commits within POSE_FSYNC_S of the last fsync skip the fsync, not the write: a
    brain killed right after one leaves its successor that pose, not the last fsynced one."""
    path = tmp_path / "rdbot.db"
    script = f"""
import math, os, signal
from rdbot.geometry import Pose
from rdbot.locate import SavedPose
from rdbot.store import Store
from rdbot.vocab import Record
store = Store({str(path)!r})
for i, at in enumerate((10.0, 10.2, 10.4)):  # the first is fsynced, the others within POSE_FSYNC_S
    pose = SavedPose(Pose(1.0 + i, 2.0, 0.5), 0.3, math.radians(4)).as_data()
    store.apply([Record("pose", pose, at)])
os.kill(os.getpid(), signal.SIGKILL)
"""
    done = subprocess.run([sys.executable, "-c", script], env={**os.environ}, capture_output=True, text=True)
    assert done.returncode == -signal.SIGKILL, done.stderr
    with Store(path) as successor:
        assert successor.restore_pose().pose == Pose(3.0, 2.0, 0.5)


def test_pose_only_commits_are_fsynced_every_POSE_FSYNC_S_and_every_state_change_at_once(tmp_path):
    """The synchronous setting each commit ran under: FULL (2) fsyncs the WAL, NORMAL (1) does not."""
    audit = {"id": "a-1", "event": "alert", "order_id": None, "actor": "system", "role": "system",
             "detail": "x"}
    pose = _pose(1.0, 2.0).data
    steps = [  # (record, brain time, the commit's setting)
        ("pose", 10.0, 2),  # the first commit is fsynced
        ("pose", 11.0, 1),  # a second later: written, not fsynced
        ("pose", 10.0 + POSE_FSYNC_S - 0.1, 1),
        ("pose", 10.0 + POSE_FSYNC_S, 2),  # due
        ("audit", 10.5 + POSE_FSYNC_S, 2),  # a state change: always fsynced before apply returns
        ("pose", 11.0 + POSE_FSYNC_S, 1),
    ]
    with Store(tmp_path / "rdbot.db") as store:
        for kind, at, expected in steps:
            store.apply([Record(kind, audit if kind == "audit" else pose, at)])
            assert store._db.execute("PRAGMA synchronous").fetchone()[0] == expected, (kind, at)


def test_the_base_counters_round_trip_with_the_pose_and_may_be_unknown(tmp_path):
    path = tmp_path / "rdbot.db"
    both = SavedPose(Pose(1.0, 2.0, 0.5), 0.3, 0.1, base_yaw=math.radians(-93.0), base_odometer_m=2.31)
    yaw_only = SavedPose(Pose(1.0, 2.0, 0.5), 0.3, 0.1, base_yaw=math.radians(12.0))
    for saved in (both, yaw_only):
        with Store(path) as store:
            store.apply([Record("pose", saved.as_data(), 3.0)])
        with Store(path) as reopened:
            assert reopened.restore_pose() == saved


_OLD_POSE_TABLE = """CREATE TABLE pose (one INTEGER PRIMARY KEY CHECK (one = 1), x REAL NOT NULL,
y REAL NOT NULL, theta REAL NOT NULL, position_m REAL NOT NULL, heading REAL NOT NULL,
brain_time REAL NOT NULL, updated_at TEXT NOT NULL)"""


def test_a_pose_row_written_before_the_counters_loads_with_them_unknown(tmp_path):
    path = tmp_path / "rdbot.db"
    with Store(path):
        pass
    db = sqlite3.connect(path)  # the pose table as a store of before the counters has it, with its row
    db.execute("DROP TABLE pose")
    db.execute(_OLD_POSE_TABLE)
    db.execute("INSERT INTO pose VALUES (1, 4.0, 5.0, 0.25, 0.2, 0.05, 9.0, '2026-12-01T00:00:00+00:00')")
    db.commit()
    db.close()
    with Store(path) as store, Store(path) as beside:  # a second opener finds the columns added
        assert store.restore_pose() == beside.restore_pose() == SavedPose(Pose(4.0, 5.0, 0.25), 0.2, 0.05)
        counted = SavedPose(Pose(4.0, 5.0, 0.25), 0.2, 0.05, 1.5, 0.4)
        store.apply([Record("pose", counted.as_data(), 10.0)])
    with Store(path) as again:
        assert again.restore_pose() == counted


def test_a_bad_counter_is_refused_naming_it(store):
    bad = {"x": 1.0, "y": 1.0, "theta": 0.0, "position_m": 0.2, "heading": 0.1, "base_odometer_m": "far"}
    expected = "saved pose field 'base_odometer_m' must be a finite number, got 'far'"
    with pytest.raises(ValueError, match=expected):
        store.apply([Record("pose", bad, 2.0)])


@pytest.mark.parametrize(("field", "value"), [("heading", -0.1), ("x", math.inf), ("base_yaw", math.nan),
                                              ("position_m", True)])
def test_a_pose_record_past_the_brains_own_form_is_still_checked(store, field, value):
    """A pose record not in the form a brain writes is refused, naming the field (SavedPose reads it)."""
    bad = {"x": 1.0, "y": 1.0, "theta": 0.0, "position_m": 0.2, "heading": 0.1, field: value}
    with pytest.raises(ValueError, match=f"saved pose field '{field}' must"):
        store.apply([Record("pose", bad, 2.0)])


def test_a_pose_record_in_another_form_is_stored_normalised(store):
    """Whole numbers become floats and a heading past pi is wrapped, as SavedPose reads them."""
    store.apply([Record("pose", {"x": 1, "y": 2, "theta": 7.0, "position_m": 0, "heading": 0.1}, 2.0)])
    saved = store.restore_pose()
    assert saved.pose == Pose(1.0, 2.0, math.remainder(7.0, math.tau)) and type(saved.pose.x) is float
