"""`rdbot scenario run --report DIR`: one self-contained page that opens in Chromium with its pictures."""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import pytest

from rdbot.cli import main
from rdbot.record import plots
from rdbot.record.reader import read
from rdbot.record.report import page, series
from rdbot.sites import demo_site

ARGS = ["scenario", "run", "--orders", "F-032,F-024", "--people", "5", "--trolleys", "2", "--seed", "4"]


@pytest.fixture(scope="module")
def reported(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, int]:
    """A two-delivery scenario run with --report and --record (the recording kept to check against)."""
    folder = tmp_path_factory.mktemp("report")
    status = main([*ARGS, "--report", str(folder / "report"), "--record", str(folder / "run.mcap"),
                   "--json", str(folder / "summary.json")])
    return folder / "report", folder / "run.mcap", status


def test_the_page_is_self_contained_and_holds_the_summary(reported):
    report, _recording, status = reported
    text = (report / "index.html").read_text()
    summary = json.loads((report / "summary.json").read_text())
    assert summary == json.loads((report.parent / "summary.json").read_text())
    assert status == (0 if summary["failed"] == summary["unfinished"] == summary["collisions"] == 0 else 1)
    assert not re.search(r"""(src|href)=["'](?!data:)""", text), "no file or URL outside the page"
    assert len(re.findall(r'<img alt="[^"]+" src="data:image/png;base64,', text)) == 3
    for delivery in summary["deliveries"]:
        assert delivery["id"] in text and delivery["room"] in text
    assert json.dumps(summary, indent=2) in html.unescape(text), "the JSON summary is on the page"


def test_the_timeline_and_the_paths_come_from_the_recording(reported):
    _report, recording, _status = reported
    s = series(read(recording))
    assert len(s.t) == len(s.est) == len(s.true) > 100
    assert s.t == sorted(s.t)
    assert max(s.error) < 1.0, "the estimate stays near the truth"
    assert "GOING_TO_ROOM" in s.state and "WAITING_DELIVERY" in s.state
    assert {o for o in s.order if o} == {"order-001", "order-002"}


def test_near_misses_are_counted_once_per_approach():
    s = plots.Series(t=[0, 1, 2, 3, 4], true=[(0, 0)] * 5, nearest_person=[1.0, 0.1, 0.1, 1.0, 0.2])
    assert [m[0] for m in s.near_misses()] == [1, 4]


def test_a_damaged_recording_is_said_on_the_page(reported, tmp_path: Path):
    report, recording, _status = reported
    data = recording.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    summary = json.loads((report / "summary.json").read_text())
    assert "is damaged at byte" in page(demo_site(), read(cut), summary)


def test_the_page_opens_in_chromium_with_its_images_loaded(reported, chromium_page, artifacts: Path):
    report, _recording, _status = reported
    chromium_page.goto((report / "index.html").resolve().as_uri())
    images = chromium_page.eval_on_selector_all(
        "img", "els => els.map(e => [e.complete, e.naturalWidth, e.naturalHeight, e.alt])")
    assert len(images) == 3
    for complete, width, height, alt in images:
        assert complete and width > 300 and height > 100, alt
    assert "delivered" in chromium_page.inner_text(".verdict")
    chromium_page.screenshot(path=str(artifacts / "report.png"), full_page=True)
