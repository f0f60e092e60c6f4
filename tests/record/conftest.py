"""Fixtures for the recording tests: one seeded scenario recorded to MCAP, with its own tally of the run.

The tally is kept by a tap of our own under the recorder's (it counts what the brain core was
given and sent, tick by tick), so that the recording is checked against the run, not against itself.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from rdbot.record.recorder import Recorder
from rdbot.record.sinks import FileSink
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.sites import demo_site

OPTIONS = SimOptions(seed=3, people=3, orders=("F-032",))


@dataclass
class Tally:
    """What the brain core did during the run, counted outside the recorder."""

    ticks: int = 0
    telemetry_bytes: int = 0
    command_bytes: int = 0
    requests: int = 0
    commands: list[tuple[float, bytes]] = field(default_factory=list)


@dataclass
class Recorded:
    path: Path
    sim: Simulation
    tally: Tally
    summary: dict[str, Any]


def count_ticks(sim: Simulation) -> Tally:
    """Wrap the brain core's tick with a counter (before any recorder wraps it)."""
    tally = Tally()
    core = sim.service.core
    inner = core.tick

    def tick(now: float, telemetry: bytes = b"", detections=(), requests=()):
        out = inner(now, telemetry, detections, requests)
        tally.ticks += 1
        tally.telemetry_bytes += len(telemetry)
        tally.command_bytes += len(out.command)
        tally.requests += len(requests)
        if out.command:
            tally.commands.append((now, out.command))
        return out

    core.tick = tick
    return tally


def record_scenario(folder: Path, options: SimOptions = OPTIONS) -> Recorded:
    """Run `options` on floor-f to completion, recorded to folder/run.mcap."""
    sim = scenario.simulation(demo_site(), folder / "data", options)
    tally = count_ticks(sim)
    recorder = Recorder.for_simulation(sim)
    path = folder / "run.mcap"
    recorder.record_to(FileSink(path))
    try:
        summary = scenario.run(sim)
    finally:
        recorder.close()
        sim.close()
    assert recorder.failure is None
    return Recorded(path, sim, tally, summary)


@pytest.fixture(scope="session")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Recorded]:
    """One delivery to F-032 among three people, recorded."""
    yield record_scenario(tmp_path_factory.mktemp("recorded"))


ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts" / "record"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


@pytest.fixture
def chromium_page() -> Iterator[Any]:
    """A page of Debian's Chromium driven by Playwright (never Playwright's own browser download)."""
    if not shutil.which(CHROMIUM):
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium, or set CHROMIUM)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        try:
            yield browser.new_page(viewport={"width": 1280, "height": 900})
        finally:
            browser.close()


@pytest.fixture
def artifacts() -> Path:
    """Where the tests leave what a person looks at (screenshots), outside git."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
