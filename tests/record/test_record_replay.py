"""Replay: a recording replays identically; a brain changed on purpose diverges where it should.

The changed brain runs the same site with one mission threshold lowered (a leg must end within
30 s): the recorded brain's delivery leg starts with the nurse's `kitchen_loaded` (a request the
recording holds), so the changed brain must first send other commands at the first navigation
step after that moment + 30 s, and not a tick before.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest
from mcap.writer import Writer

from rdbot.cli import main
from rdbot.record import topics as t
from rdbot.record.reader import read
from rdbot.record.replay import ReplayError, describe, replay
from rdbot.sites import demo_site
from rdbot.sites.loader import SHIPPED

LEG_TIMEOUT_S = 30.0


def test_a_replay_of_a_recording_is_identical(recorded):
    result = replay(read(recorded.path), demo_site())
    assert result.identical, describe(result)
    assert result.ticks == recorded.tally.ticks
    assert result.command_bytes == recorded.tally.command_bytes
    assert describe(result).startswith("identical:")


def test_the_command_line_says_identical(recorded, capsys):
    assert main(["replay", str(recorded.path)]) == 0
    assert capsys.readouterr().out.startswith("identical: ")


def _loaded_at(recorded) -> float:
    return next(tick["now"] for _, tick in read(recorded.path).json(t.TICK)
                for request in tick["requests"] if request["action"] == "kitchen_loaded")


def test_a_brain_with_a_threshold_changed_diverges_at_the_right_time(recorded):
    site = demo_site()
    changed = dataclasses.replace(site, mission_settings={**site.mission_settings,
                                                         "leg_timeout_s": LEG_TIMEOUT_S})
    result = replay(read(recorded.path), changed)
    assert not result.identical
    d = result.divergence
    due = _loaded_at(recorded) + LEG_TIMEOUT_S
    nav_step = 0.2
    assert due <= d.now <= due + nav_step + 0.05, describe(result)
    assert d.expected != d.got
    assert d.state["state"] == "RETURNING_HOME", "the changed brain has given the leg up"
    text = describe(result)
    assert f"{d.at_s:.3f} s" in text and "expected " in text and ", got " in text and "brain: state" in text


def _site_copy(tmp_path: Path, changes: dict[str, str], tail: str = "") -> Path:
    """floor-f's files copied, with `changes` made to site.toml and `tail` added at its end."""
    folder = tmp_path / "site"
    shutil.copytree(SHIPPED / "floor-f", folder)
    toml = folder / "site.toml"
    text = toml.read_text()
    for old, new in changes.items():
        assert old in text
        text = text.replace(old, new, 1)
    toml.write_text(text + tail)
    return folder


def test_the_command_line_reports_the_divergence_of_a_changed_site_file(recorded, tmp_path: Path, capsys):
    folder = _site_copy(tmp_path, {}, f"\n[mission]\nleg_timeout_s = {LEG_TIMEOUT_S}\n")
    assert main(["replay", str(recorded.path), "--site", str(folder)]) == 1
    out = capsys.readouterr().out
    assert out.startswith("diverged at ") and "expected " in out and "brain: state" in out


def test_a_recording_of_another_site_is_refused_with_exit_2(recorded, tmp_path: Path, capsys):
    folder = _site_copy(tmp_path, {'name = "floor-f"': 'name = "floor-g"'})
    assert main(["replay", str(recorded.path), "--site", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "recording of site 'floor-f', not 'floor-g'" in err and err.count("\n") == 1


def _with_metadata(source: Path, target: Path, name: str, changes: dict[str, str]) -> Path:
    rec = read(source)
    with target.open("wb") as file:
        writer = Writer(file)
        writer.start()
        ids = {}
        for topic, info in rec.topics.items():
            schema = writer.register_schema(info.schema_name, info.schema_encoding, info.schema)
            ids[topic] = writer.register_channel(topic, info.encoding, schema)
        for key, values in rec.metadata.items():
            writer.add_metadata(key, values | changes if key == name else values)
        for entry in rec.entries:
            writer.add_message(ids[entry.topic], entry.log_time, entry.data, entry.log_time)
        writer.finish()
    return target


def test_a_recording_of_another_wire_is_refused_with_exit_2(recorded, tmp_path: Path, capsys):
    other = _with_metadata(recorded.path, tmp_path / "old.mcap", t.METADATA, {"protocol": "0123456789abcdef"})
    assert main(["replay", str(other)]) == 2
    err = capsys.readouterr().err
    assert "another version of the wire" in err and err.count("\n") == 1


def test_a_recording_that_starts_mid_mission_is_refused(recorded, tmp_path: Path):
    other = _with_metadata(recorded.path, tmp_path / "mid.mcap", "start", {"mission": "resumed"})
    with pytest.raises(ReplayError, match="mission under way"):
        replay(read(other), demo_site())


def test_a_cut_recording_replays_up_to_the_damage_with_a_warning(recorded, tmp_path: Path, capsys):
    data = recorded.path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    assert main(["replay", str(cut)]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("identical: ")
    assert captured.err.startswith("rdbot: warning: ") and captured.err.count("\n") == 1
    assert "Traceback" not in captured.err


def test_an_extracted_piece_replays_and_holds_only_its_window(recorded, tmp_path: Path, capsys):
    case = tmp_path / "case.mcap"
    assert main(["replay", str(recorded.path), "--extract", "40", "60", "-o", str(case)]) == 0
    piece = read(case)
    assert piece.metadata["extract"]["from_s"] == "40" and piece.metadata[t.METADATA]["site"] == "floor-f"
    late = [e for e in piece.entries if e.topic == t.SIM_TRUTH]
    assert late and all(40e9 <= e.log_time <= 60e9 for e in late)
    assert max(e.log_time for e in piece.entries) <= 60e9
    result = replay(piece, demo_site())
    assert result.identical and result.brain_s == pytest.approx(60.0, abs=0.1)
    capsys.readouterr()


@pytest.mark.parametrize(("argv", "named"), [
    (["--extract", "5", "2", "-o", "x.mcap"], "0 <= T0 < T1"),
    (["--extract", "1", "2"], "needs -o"),
    (["-o", "x.mcap"], "-o is for --extract"),
])
def test_bad_extract_arguments_are_refused_by_name(recorded, capsys, argv, named):
    assert main(["replay", str(recorded.path), *argv]) == 2
    assert named in capsys.readouterr().err
