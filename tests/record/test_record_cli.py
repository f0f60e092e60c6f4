"""Recording's command-line mistakes are one `rdbot: error:` line naming the option, exit 2; the layout."""

from __future__ import annotations

import os
import tty
from collections.abc import Iterator
from pathlib import Path

import pytest

from rdbot.cli import main
from rdbot.record.layout import layout_json

DOCS = Path(__file__).resolve().parents[2] / "docs"


@pytest.fixture(autouse=True)
def _own_data_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "home"))


@pytest.fixture
def serial_port() -> Iterator[str]:
    master, slave = os.openpty()
    tty.setraw(slave)
    yield os.ttyname(slave)
    os.close(master)
    os.close(slave)


def _refused(capsys, argv: list[str], *named: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("rdbot: error: ") and err.count("\n") == 1, err
    for text in named:
        assert text in err, err


def test_scenario_record_and_report_paths_are_checked_before_the_run(capsys, tmp_path: Path):
    (tmp_path / "a-file").write_text("x")
    missing = str(tmp_path / "no" / "run.mcap")
    _refused(capsys, ["scenario", "run", "--record", missing], "--record", "no folder")
    _refused(capsys, ["scenario", "run", "--record", str(tmp_path)], "--record", "is a folder")
    _refused(capsys, ["scenario", "run", "--report", str(tmp_path / "a-file")], "--report", "is a file")


def test_sim_foxglove_port_out_of_range_is_refused(capsys, tmp_path: Path):
    _refused(capsys, ["sim", "--port", "0", "--data", str(tmp_path), "--foxglove", "70000"], "--foxglove")


@pytest.mark.parametrize(("extra", "named"), [
    (["--record-limits", "100,2000"], "four numbers"),
    (["--record-limits", "100,50,60,500"], "must not exceed"),
    (["--record-limits", "a,b,c,d"], "--record-limits"),
])
def test_brain_record_limits_are_refused_by_name(capsys, tmp_path: Path, serial_port: str, extra, named):
    argv = ["brain", "--serial", serial_port, "--data", str(tmp_path / "d"),
            "--record", str(tmp_path / "rec")]
    _refused(capsys, [*argv, *extra], "--record-limits", named)


def test_brain_record_must_be_a_folder(capsys, tmp_path: Path, serial_port: str):
    (tmp_path / "a-file").write_text("x")
    _refused(capsys, ["brain", "--serial", serial_port, "--data", str(tmp_path / "d"),
                      "--record", str(tmp_path / "a-file")], "--record", "is a file")


def test_replay_of_a_file_that_is_no_recording_is_one_line(capsys, tmp_path: Path):
    (tmp_path / "x.mcap").write_text("not mcap")
    _refused(capsys, ["replay", str(tmp_path / "x.mcap")], "not an MCAP recording")


def test_the_layout_in_docs_is_the_generated_one():
    assert (DOCS / "foxglove-layout.json").read_text() == layout_json(), (
        "regenerate it: python -m rdbot.record.layout > docs/foxglove-layout.json")
