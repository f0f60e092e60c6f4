"""`rdbot scenario suite`: runs in parallel processes merge to the same result as one by one; its index
page opens in Chromium and links every run's report page."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rdbot.cli import main
from rdbot.record.schedule import longest_first
from rdbot.record.suite import Entry, comparable, load_suite, shipped_suites

TINY = """
[suite]
name = "tiny"
description = "three short runs, one of them failing its checks"

[[run]]
name = "kitchen-door"
seed = 3
orders = ["F-032"]
max_sim_s = 45
expect = { unfinished = 1, collisions = 0 }

[[run]]
name = "people-about"
seed = 4
people = 2
orders = ["f 024"]
max_sim_s = 30
expect = { unfinished = 1, collisions = 0 }

[[run]]
name = "cut-short"
seed = 5
orders = ["F-030"]
faults = "drop=0.002"
max_sim_s = 25
"""


@pytest.fixture(scope="module")
def suites(tmp_path_factory: pytest.TempPathFactory):
    """The tiny suite run with --jobs 2 (and --report) and with --jobs 1: (folder, status, merged) each."""
    folder = tmp_path_factory.mktemp("suite")
    path = folder / "tiny.toml"
    path.write_text(TINY)
    out = {}
    for jobs, extra in ((2, ["--report", str(folder / "report")]), (1, [])):
        result = folder / f"{jobs}.json"
        status = main(["scenario", "suite", str(path), "--jobs", str(jobs), "--json", str(result), *extra])
        out[jobs] = (status, json.loads((folder / f"{jobs}.json").read_text()))
    return folder, out


def test_two_jobs_merge_to_the_same_result_as_one(suites):
    _folder, out = suites
    merged2, merged1 = out[2][1], out[1][1]
    assert comparable(merged2) == comparable(merged1)
    assert [r["name"] for r in merged2["runs"]] == ["kitchen-door", "people-about", "cut-short"], "in order"
    assert merged2["runs"][1]["summary"]["seed"] == 4 and merged2["runs"][1]["options"]["orders"] == ["F-024"]
    assert (merged2["jobs"], merged1["jobs"]) == (2, 1)


def test_a_run_failing_its_checks_fails_the_suite(suites):
    _folder, out = suites
    status, merged = out[2]
    assert status == out[1][0] == 1
    assert (merged["passed"], merged["failed"]) == (2, 1)
    failed = merged["runs"][2]
    assert not failed["passed"] and failed["failures"] == ["unfinished 1, expected 0"]
    assert merged["sim_s"] == pytest.approx(45 + 30 + 25, abs=0.5)


def test_the_index_opens_in_chromium_and_links_each_run_page(suites, chromium_page, artifacts: Path):
    folder, out = suites
    index = folder / "report" / "index.html"
    assert json.loads((folder / "report" / "summary.json").read_text())["runs"] == out[2][1]["runs"]
    chromium_page.goto(index.resolve().as_uri())
    links = chromium_page.eval_on_selector_all("a", "els => els.map(e => [e.textContent, e.href])")
    assert [name for name, _ in links] == ["kitchen-door", "people-about", "cut-short"]
    assert "2 passed, 1 failed" in chromium_page.inner_text(".verdict")
    chromium_page.screenshot(path=str(artifacts / "suite-index.png"), full_page=True)
    for name, href in links:
        chromium_page.goto(href)
        assert chromium_page.title().startswith("R.D scenario on floor-f"), name
        images = chromium_page.eval_on_selector_all("img", "els => els.map(i => [i.complete, i.width])")
        assert len(images) == 3 and all(done and width > 300 for done, width in images), name


def test_the_shipped_suite_loads():
    assert "standard" in shipped_suites()
    suite = load_suite("standard")
    assert len(suite.runs) >= 5 and len({r.name for r in suite.runs}) == len(suite.runs)


def test_the_longest_runs_start_first_and_equal_ones_in_the_suite_order():
    runs = load_suite("standard").runs
    names = [runs[i].name for i in longest_first(runs)]
    assert names[:2] == ["standard-three-deliveries", "three-deliveries-crowd"]  # three round trips each
    assert names.index("line-cut-mid-run") < names.index("far-room-quiet")  # the same room, a faulty line
    assert names[-1] == "noisy-line"  # one delivery to a near room
    capped = Entry("capped", orders=("F-041",), max_sim_s=20.0)
    crowded = Entry("crowded", orders=("F-041",), people=100)
    assert longest_first([capped, Entry("near", orders=("F-024",)), crowded]) == [2, 1, 0]


@pytest.mark.parametrize(("text", "named"), [
    ('[[run]]\nname = "a"\norders = ["F-999"]\n', "run[0]: orders: unknown room 'F-999'"),
    ('[[run]]\nname = "a"\npeeple = 3\n', "run[0]: peeple: unknown key"),
    ('[[run]]\nname = "a"\nfaults = "drop=2"\n', "run[0]: faults:"),
    ('[[run]]\nname = "a"\n[[run]]\nname = "a"\n', "more than one run"),
    ("[suite]\nname = 'empty'\n", "no runs"),
])
def test_a_bad_suite_file_is_refused_naming_the_key(tmp_path: Path, capsys, text: str, named: str):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["scenario", "suite", str(path)]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err


def test_jobs_below_one_and_an_unknown_suite_are_refused(capsys):
    assert main(["scenario", "suite", "--jobs", "0"]) == 2
    assert "--jobs must be 1 or more" in capsys.readouterr().err
    assert main(["scenario", "suite", "no-such-suite"]) == 2
    assert "shipped suites: standard" in capsys.readouterr().err
