"""A brain process killed with SIGKILL mid-mission, again and again, loses and duplicates nothing."""

from __future__ import annotations

import collections
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

from rdbot.mission import OrderStatus
from rdbot.store import Store

DRIVER = Path(__file__).with_name("store_driver.py")
ORDERS = 10  # about 7 commits each
ONCE = ("created", "started", "loaded", "code_attempt", "hatch_opened", "tray_removed", "delivered")


def _committed(lines: list[str]) -> list[str]:
    return [audit_id for line in lines if line.startswith("{") for audit_id in json.loads(line)["audit"]]


def _run_and_kill(path: Path, lines_before_kill: int) -> list[str]:
    """Let the driver commit that many batches, let it loose for a few more, then SIGKILL it."""
    proc = subprocess.Popen(
        [sys.executable, str(DRIVER), str(path), str(ORDERS), "paced"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    lines = []
    for _ in range(lines_before_kill):
        lines.append(proc.stdout.readline())
        proc.stdin.write("go\n")
        proc.stdin.flush()
    proc.stdin.write("go\n" * 5)  # it is working when the kill lands
    proc.stdin.flush()
    os.kill(proc.pid, signal.SIGKILL)
    lines += proc.stdout.readlines()
    proc.wait(timeout=30)
    proc.stdin.close()
    proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    assert "done\n" not in lines, "the driver finished before it was killed"
    return _committed(lines)


def test_sigkill_mid_mission_then_restart_loses_and_duplicates_nothing(tmp_path):
    path = tmp_path / "rdbot.db"
    committed = []
    for lines_before_kill in (4, 11, 7, 15):
        committed += _run_and_kill(path, lines_before_kill)
    finish = subprocess.run(
        [sys.executable, str(DRIVER), str(path), str(ORDERS)], capture_output=True, text=True, timeout=120
    )
    assert finish.returncode == 0, finish.stderr
    assert finish.stdout.endswith("done\n")
    committed += _committed(finish.stdout.splitlines())

    with Store(path) as store:
        orders = store.orders()
        audit = store.audit(limit=100_000)
    assert [s.order.id for s in orders] == [f"O{n}" for n in range(ORDERS)]
    assert all(s.order.status is OrderStatus.DELIVERED and s.order.code is None for s in orders)
    stored_ids = [entry.id for entry in audit]
    assert len(stored_ids) == len(set(stored_ids))
    assert set(committed) <= set(stored_ids), "a committed audit row was lost"
    assert sum(entry.event == "resumed" for entry in audit) == 5  # one per start after the first
    for n in range(ORDERS):
        events = collections.Counter(e.event for e in audit if e.order_id == f"O{n}")
        assert {event: events[event] for event in ONCE} == dict.fromkeys(ONCE, 1), f"O{n}: {events}"
        assert events["arrived"] == 2, f"O{n}: kitchen and room, once each: {events}"
