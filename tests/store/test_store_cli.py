"""`rdbot store orders | audit`: what an auditor reads from the file, without any code."""

from __future__ import annotations

import json

from store_support import S, Shell

from rdbot.cli import main
from rdbot.store import Store


def _delivered_store(path):
    with Store(path) as store:
        shell = Shell(store)
        shell.order("A1")
        shell.order("B1", "F-025")
        while shell.m.state is not S.MISSION_IDLE:
            shell.step()


def test_orders_prints_one_json_line_per_order_without_codes(tmp_path, capsys):
    path = tmp_path / "rdbot.db"
    _delivered_store(path)
    assert main(["store", "orders", str(path)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["id"], r["status"]) for r in rows] == [("A1", "delivered"), ("B1", "delivered")]
    assert all("code" not in r and r["created_at"].endswith("+00:00") for r in rows)
    assert main(["store", "orders", str(path), "--room", "F-025"]) == 0
    assert [json.loads(line)["id"] for line in capsys.readouterr().out.splitlines()] == ["B1"]


def test_audit_prints_an_orders_trail(tmp_path, capsys):
    path = tmp_path / "rdbot.db"
    _delivered_store(path)
    assert main(["store", "audit", str(path), "--order", "B1", "--limit", "3"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["event"] for r in rows] == ["hatch_opened", "tray_removed", "delivered"]
    assert main(["store", "audit", str(path), "--limit", "1000"]) == 0
    out = capsys.readouterr().out
    assert "code_attempt" in out and "123456" not in out and "234567" not in out


def test_user_mistakes_are_one_line_errors(tmp_path, capsys):
    assert main(["store", "orders", str(tmp_path / "missing.db")]) == 2
    missing = tmp_path / "missing.db"
    assert capsys.readouterr().err.startswith(f"rdbot: error: no store file at {missing}: give the path of")
    junk = tmp_path / "junk.db"
    junk.write_text("hello" * 1000)
    assert main(["store", "audit", str(junk)]) == 2
    assert "is not an R.D store" in capsys.readouterr().err
    _delivered_store(tmp_path / "rdbot.db")
    assert main(["store", "audit", str(tmp_path / "rdbot.db"), "--limit", "0"]) == 2
    assert "--limit must be at least 1, got 0" in capsys.readouterr().err
