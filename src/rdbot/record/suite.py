"""A scenario suite: a named set of seeded scenarios, run in parallel processes, merged in order.

    suite = load_suite("standard")                 # src/rdbot/record/suites/standard.toml, or a file
    merged = run_suite(suite, jobs=2, report=Path("report"), on_done=print)

A suite is data (a TOML file, `[[run]]` tables; docs/simulator.md): each run names its site,
seed, orders, people, trolleys, link faults, start charge, time limit and camera - the options
of `rdbot scenario run` - and what its summary must show (`expect`, by default no failed or
unfinished delivery and no collision, the exit rule of `scenario run`). Runs are independent, so
`run_suite` hands them to `jobs` processes (`concurrent.futures`), the longest first
(`schedule.longest_first`: the workers finish together), and merges their outcomes in the
suite's order, whatever order they start and finish in: the merged result of a seeded suite is
the same for any `jobs` (but for the wall-clock figures).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from rdbot.record.schedule import longest_first
from rdbot.sites.fields import Problems, read_toml

SHIPPED = Path(__file__).with_name("suites")
DEFAULT_ORDERS = ("F-032", "F-024", "F-041")
DEFAULT_EXPECT: Mapping[str, Any] = {"failed": 0, "unfinished": 0, "collisions": 0}
WALL_KEYS = ("wall_s", "rtf")  # the only figures of a summary that differ between two runs of a seed
_KEYS = ("name", "site", "seed", "orders", "people", "trolleys", "faults", "battery", "max_sim_s", "camera",
         "expect")


@dataclass(frozen=True, slots=True)
class Entry:
    """One run of a suite: the options of `rdbot scenario run`, and what its summary must hold."""

    name: str
    site: str = "floor-f"
    seed: int = 0
    orders: tuple[str, ...] = DEFAULT_ORDERS
    people: int = 0
    trolleys: int = 0
    faults: str = ""
    battery: float | None = None
    max_sim_s: float | None = None
    camera: str = "geometric"
    expect: Mapping[str, Any] = field(default_factory=lambda: dict(DEFAULT_EXPECT))

    def failures(self, summary: Mapping[str, Any]) -> list[str]:
        """What of `expect` the summary does not show, one phrase each (empty: the run passed)."""
        return [f"{key} {summary.get(key)!r}, expected {want!r}" for key, want in self.expect.items()
                if summary.get(key) != want]


@dataclass(frozen=True, slots=True)
class Suite:
    """A named, ordered set of runs."""

    name: str
    description: str
    runs: tuple[Entry, ...]


def shipped_suites() -> list[str]:
    """The names of the suites shipped with R.D."""
    return sorted(p.stem for p in SHIPPED.glob("*.toml"))


def load_suite(name_or_path: str | Path) -> Suite:
    """A shipped suite by name, or a suite file; SiteError naming every bad key of the file."""
    text = str(name_or_path)
    path = SHIPPED / f"{text}.toml" if text in shipped_suites() else Path(name_or_path)
    problems = Problems(path.name)
    if not path.is_file():
        problems.add("", f"no suite file {path} (shipped suites: {', '.join(shipped_suites())})")
    read = read_toml(path, problems) if path.is_file() else None
    doc = read[1] if read is not None else {}
    problems.only(doc, ("suite", "run"))
    head = doc.get("suite", {})
    if not isinstance(head, dict):
        problems.add("suite", f"expected a table, got {head!r}")
        head = {}
    problems.only(head, ("name", "description"), "suite")
    runs = tuple(_entry(table, f"run[{i}]", problems) for i, table in enumerate(problems.tables(doc, "run")))
    if read is not None and not runs:
        problems.add("run", "no runs: add at least one [[run]] table with a name")
    names = [r.name for r in runs]
    for name in sorted({n for n in names if names.count(n) > 1}):
        problems.add("run", f"the name {name!r} is given to more than one run: names must differ")
    problems.raise_if_any()
    return Suite(str(head.get("name", path.stem)), str(head.get("description", "")), runs)


def _entry(table: Mapping[str, Any], where: str, problems: Problems) -> Entry:
    """One [[run]] table as an Entry (problems recorded, defaults kept where a value is bad)."""
    from rdbot.sites import SiteError, resolve_site
    from rdbot.sites.spelling import room_spelling

    problems.only(table, _KEYS, where)
    default = Entry("")
    name = problems.text(table, "name", where) or ""
    site_name = problems.text(table, "site", where, default.site) or default.site
    orders = table.get("orders", list(default.orders))
    if not (isinstance(orders, list) and orders and all(isinstance(o, str) for o in orders)):
        problems.add(f"{where}: orders", f"expected a list of rooms, e.g. [\"F-032\"], got {orders!r}")
        orders = list(default.orders)
    try:
        site = resolve_site(site_name)
        orders = [room_spelling(site.rooms, o) for o in orders]
        for room in orders:
            if room not in site.rooms:
                known = ", ".join(site.rooms)
                problems.add(f"{where}: orders", f"unknown room {room!r}; {site.name} has {known}")
    except (SiteError, OSError, ValueError) as exc:
        problems.add(f"{where}: site", str(exc).splitlines()[0])
    faults = table.get("faults", "")
    try:
        from rdbot.protocol import parse_faults

        parse_faults(faults)
    except (ValueError, AttributeError) as exc:
        problems.add(f"{where}: faults", f"{exc} (e.g. \"drop=0.01,flip=0.001,cut=60+5\")")
        faults = ""
    battery = problems.number(table, "battery", where, None)
    if battery is not None and not 0 <= battery <= 100:
        problems.add(f"{where}: battery", f"expected a charge in percent from 0 to 100, got {battery}")
    camera = problems.text(table, "camera", where, default.camera)
    if camera not in ("geometric", "frames"):
        problems.add(f"{where}: camera", f"expected \"geometric\" or \"frames\", got {camera!r}")
    expect = table.get("expect", dict(DEFAULT_EXPECT))
    if not isinstance(expect, dict):
        problems.add(f"{where}: expect", f"expected a table of summary values, e.g. {{ delivered = 1 }}, "
                     f"got {expect!r}")
        expect = dict(DEFAULT_EXPECT)
    return Entry(
        name=name, site=site_name, seed=problems.integer(table, "seed", where, 0, low=0) or 0,
        orders=tuple(orders), people=problems.integer(table, "people", where, 0, low=0) or 0,
        trolleys=problems.integer(table, "trolleys", where, 0, low=0) or 0, faults=faults,
        battery=battery, max_sim_s=problems.number(table, "max_sim_s", where, None, positive=True),
        camera=camera or default.camera, expect=expect,
    )


def sim_options(site: Any, entry: Entry) -> Any:
    """The `SimOptions` of a run, built as `rdbot scenario run` builds them from its options."""
    from rdbot.protocol import parse_faults
    from rdbot.run.lockstep import SimOptions, scenario_trolleys

    return SimOptions(seed=entry.seed, people=entry.people,
                      obstacles=scenario_trolleys(site, entry.trolleys, entry.seed),
                      faults=parse_faults(entry.faults), orders=entry.orders, battery_pct=entry.battery,
                      camera_frames=entry.camera == "frames")


def run_entry(entry: Entry, report: Path | None = None) -> dict[str, Any]:
    """Run one entry to completion (in this process); its outcome, with a report page in `report`."""
    from rdbot.record.reader import read
    from rdbot.record.recorder import Recorder
    from rdbot.record.report import write_report
    from rdbot.record.sinks import FileSink
    from rdbot.run import scenario
    from rdbot.sites import resolve_site

    site = resolve_site(entry.site)
    began = time.process_time()
    with tempfile.TemporaryDirectory(prefix="rdbot-suite-") as tmp:
        sim = scenario.simulation(site, Path(tmp), sim_options(site, entry))
        recording = Path(tmp) / "run.mcap"
        recorder = None
        if report is not None:
            recorder = Recorder.for_simulation(sim)
            recorder.record_to(FileSink(recording))
        try:
            summary = scenario.run(sim, max_sim_s=entry.max_sim_s)
        finally:
            if recorder is not None:
                recorder.close()
            sim.close()
        if report is not None:
            write_report(report, site, read(recording), summary)
    failures = entry.failures(summary)
    return {"name": entry.name, "options": entry_data(entry), "passed": not failures, "failures": failures,
            "summary": summary,
            "cpu_s": round(time.process_time() - began, 2)}


def report_folder(report: Path, index: int, entry: Entry) -> Path:
    """Where run number `index` of a suite puts its page: DIR/NN-name/."""
    safe = "".join(c if c.isalnum() or c in "-_." else "-" for c in entry.name)
    return report / f"{index + 1:02d}-{safe}"


def run_suite(suite: Suite, *, jobs: int = 1, report: Path | None = None,
              on_done: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Every run of `suite` in `jobs` processes; the outcomes merged in the suite's order.

    `on_done` hears each outcome as its run finishes (in finishing order). With `report`, each
    run writes its page into `report_folder(report, i, entry)`.
    """
    if jobs < 1:
        raise ValueError(f"jobs must be 1 or more, got {jobs}")
    wall = time.perf_counter()
    outcomes: list[dict[str, Any] | None] = [None] * len(suite.runs)
    with ProcessPoolExecutor(max_workers=min(jobs, len(suite.runs))) as pool:
        runs = suite.runs
        futures = {pool.submit(run_entry, runs[i], report and report_folder(report, i, runs[i])): i
                   for i in longest_first(runs)}  # the longest first: the workers finish together
        for future in as_completed(futures):
            entry = suite.runs[futures[future]]
            try:
                outcome = future.result()
            except Exception as exc:  # one run's crash is that run's failure, not the suite's end
                outcome = {"name": entry.name, "options": entry_data(entry), "passed": False, "summary": None,
                           "failures": [f"the run stopped with an error: {exc!r}"], "cpu_s": 0.0}
            if report is not None and outcome["summary"] is not None:
                page = report_folder(report, futures[future], entry) / "index.html"
                outcome["report"] = page.relative_to(report).as_posix()
            outcomes[futures[future]] = outcome
            if on_done is not None:
                on_done(outcome)
    done = [o for o in outcomes if o is not None]
    sim_s = sum(o["summary"]["sim_s"] for o in done if o["summary"] is not None)
    wall_s = time.perf_counter() - wall
    return {
        "suite": suite.name, "jobs": jobs, "runs": done,
        "passed": sum(o["passed"] for o in done), "failed": sum(not o["passed"] for o in done),
        "sim_s": round(sim_s, 1), "cpu_s": round(sum(o["cpu_s"] for o in done), 2),
        "wall_s": round(wall_s, 2),
        "sim_s_per_wall_s": round(sim_s / wall_s, 1) if wall_s > 0 else None,
    }


def comparable(merged: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The merged runs without what depends on the machine (wall and CPU time) or on --report: equal
    for any `jobs`."""
    return [{**{k: v for k, v in run.items() if k not in ("cpu_s", "report")},
             "summary": {k: v for k, v in (run["summary"] or {}).items() if k not in WALL_KEYS}}
            for run in merged["runs"]]


def format_merged(merged: Mapping[str, Any]) -> str:
    """The merged result as a person reads it: one line per run, then the totals."""
    lines = []
    for run in merged["runs"]:
        s = run["summary"]
        verdict = "ok  " if run["passed"] else "FAIL"
        why = f"  ({'; '.join(run['failures'])})" if run["failures"] else ""
        said = "no summary" if s is None else (
            f"{s['delivered']} delivered, {s['failed']} failed, {s['unfinished']} unfinished, "
            f"{s['collisions']} collisions, {s['sim_s']:.0f} s")
        lines.append(f"{verdict} {run['name']:32} {said}{why}")
    lines.append(f"suite {merged['suite']}: {merged['passed']} passed, {merged['failed']} failed; "
                 f"{merged['sim_s'] / 3600:.2f} simulated hours in {merged['wall_s']:.1f} s wall with "
                 f"{merged['jobs']} job(s): {merged['sim_s_per_wall_s']}x real time")
    return "\n".join(lines)


def entry_data(entry: Entry) -> dict[str, Any]:
    """An entry as JSON-able data (for the merged report)."""
    return {**asdict(entry), "orders": list(entry.orders), "expect": dict(entry.expect)}
