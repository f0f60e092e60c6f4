"""Rotating recordings stay within their budget, oldest first; a full disk stops recording, not the robot."""

from __future__ import annotations

from pathlib import Path

import pytest

from rdbot.record import topics as t
from rdbot.record.reader import read
from rdbot.record.recorder import Recorder
from rdbot.record.replay import ReplayError, replay
from rdbot.record.sinks import ROTATION, FileSink, Limits, RotatingSink
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import demo_site

KB = 1000


def _sim(folder: Path, **options):
    return scenario.simulation(demo_site(), folder / "data", SimOptions(seed=2, orders=("F-024",), **options))


def test_rotating_files_keep_the_budget_deleting_the_oldest_first(tmp_path: Path):
    sim = _sim(tmp_path)
    limits = Limits(file_bytes=150 * KB, total_bytes=500 * KB, file_s=3600.0, min_free_bytes=0)
    sink = RotatingSink(tmp_path / "rec", limits)
    recorder = Recorder.for_simulation(sim)
    recorder.record_to(sink)
    made: list[Path] = []
    opened_at = 0.0
    while sim.now < max(400.0, opened_at + 0.1):  # a file a tick's messages open gets the next ticks
        sim.step()
        if sink.current is not None and (not made or made[-1] != sink.current):
            made.append(sink.current)
            opened_at = sim.now
    recorder.close()
    sim.close()
    left = sink.files()
    assert len(made) >= 5, "the files rotate"
    assert sink.deleted == made[: len(sink.deleted)] and sink.deleted, "the oldest go first"
    assert left == made[len(sink.deleted):]
    assert sum(p.stat().st_size for p in left[:-1]) + limits.file_bytes <= limits.total_bytes
    for path in left:  # every file stands alone: its metadata and the map, then the run
        rec = read(path)
        assert rec.metadata[ROTATION]["file"] == str(made.index(path) + 1)
        with pytest.raises(ReplayError, match="rotating recording"):
            replay(rec, demo_site())
        assert rec.damage is None
        assert rec.metadata[t.METADATA]["site"] == "floor-f"
        assert rec.count(t.WALLS) == rec.count(t.INFLATED) == 1
        assert rec.count(t.TICK) > 0


def test_a_full_disk_stops_recording_with_an_alert_and_the_delivery_goes_on(tmp_path: Path):
    sim = _sim(tmp_path)
    heard = []
    sim.service.subscribe(heard.append)
    recorder = Recorder.for_simulation(sim, log=lambda _text: None)
    path = tmp_path / "run.mcap"
    recorder.record_to(FileSink(path, min_free_bytes=10**18))  # no disk has that much room left
    result = scenario.run(sim)
    sim.close()
    assert recorder.failure is not None and "MB left on the disk" in recorder.failure
    alerts = [m for m in heard if m.action == "alert" and m.data.get("kind") == "recorder"]
    assert len(alerts) == 1 and alerts[0].staff_only and "recording stopped" in alerts[0].data["msg"]
    assert result["delivered"] == 1, "the robot keeps working"
    rec = read(path)
    assert rec.damage is None and 0 < rec.count(t.TICK) < 100, "the file is whole up to the stop"


@pytest.mark.parametrize(("limits", "named"), [
    ({"file_bytes": 0}, "file_bytes"), ({"file_bytes": 10, "total_bytes": 5}, "must not exceed"),
    ({"min_free_bytes": -1}, "min_free_bytes"), ({"file_s": 0}, "file_s"),
])
def test_limits_out_of_range_are_refused_by_name(limits, named):
    with pytest.raises(ValueError, match=named):
        Limits(**limits)
