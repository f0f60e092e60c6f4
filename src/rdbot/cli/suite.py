"""`rdbot scenario suite`: its options, a progress bar while the runs go, and the merged report
(the runs themselves: rdbot.record.suite)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError


def add_verb(verbs: Any) -> None:
    """Add `rdbot scenario suite` to the `scenario` command's verbs."""
    suite = verbs.add_parser("suite", help="run a named set of scenarios, several at once, one merged report",
                             description="Run every scenario of a suite (a shipped one or a TOML file) in "
                             "--jobs processes; print the merged result in order; exit 1 if any run fails.")
    add_options(suite)
    suite.set_defaults(run=command)


def add_options(parser: argparse.ArgumentParser) -> None:
    """The suite's name or file, --jobs, --report and --json."""
    parser.add_argument("suite", nargs="?", default="standard", metavar="SUITE",
                        help="a shipped suite's name or a suite file (TOML; default %(default)s)")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="run N scenarios at once, each in its own process (default %(default)s)")
    parser.add_argument("--report", type=Path, default=None, metavar="DIR",
                        help="write DIR/index.html linking each run's report page (DIR/NN-name/index.html)")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH",
                        help="also write the merged result as JSON here")


def command(args: argparse.Namespace) -> int:
    """Run the suite; 0 if every run passed its checks, 1 if any failed."""
    from rdbot.record.report import write_index
    from rdbot.record.suite import format_merged, load_suite, run_suite
    from rdbot.sites import SiteError

    if args.jobs < 1:
        raise CliError(f"--jobs must be 1 or more, got {args.jobs}")
    try:
        suite = load_suite(args.suite)
    except SiteError as exc:
        raise CliError(str(exc)) from None
    if args.report is not None and args.report.exists() and not args.report.is_dir():
        raise CliError(f"--report {args.report} is a file: give a folder (it is created if missing)")
    if args.json is not None and not args.json.parent.is_dir():
        raise CliError(f"--json {args.json}: no folder {args.json.parent}: create it or choose another path")
    with _Progress(len(suite.runs), suite.name) as progress:
        merged = run_suite(suite, jobs=args.jobs, report=args.report, on_done=progress.done)
    print(format_merged(merged))
    try:
        if args.report is not None:
            print(f"report: {write_index(args.report, merged)}")
        if args.json is not None:
            args.json.write_text(json.dumps(merged, indent=2) + "\n")
    except OSError as exc:
        raise CliError(f"cannot write the suite's results: {exc.strerror or exc}") from None
    return 0 if merged["failed"] == 0 else 1


class _Progress:
    """Runs done, simulated hours and failures so far: a `rich` bar on a terminal, else a line per run."""

    def __init__(self, total: int, name: str) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._console = Console(stderr=True)
        self._live = self._console.is_terminal and os.environ.get("TERM") != "dumb"
        self._total, self._count, self._failed, self._sim_s = total, 0, 0, 0.0
        self._bar = Progress(
            TextColumn(f"suite {name}"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
            TextColumn("{task.fields[hours]:.2f} simulated h"), TextColumn("{task.fields[failed]} failed"),
            TimeElapsedColumn(), console=self._console, disable=not self._live,
        )
        self._task = self._bar.add_task("suite", total=total, hours=0.0, failed=0)

    def __enter__(self) -> _Progress:
        self._bar.start()
        return self

    def __exit__(self, *_exc: Any) -> None:
        self._bar.stop()

    def done(self, outcome: dict[str, Any]) -> None:
        """One run finished."""
        self._count += 1
        self._failed += not outcome["passed"]
        self._sim_s += outcome["summary"]["sim_s"] if outcome["summary"] is not None else 0.0
        self._bar.update(self._task, advance=1, hours=self._sim_s / 3600, failed=self._failed)
        if not self._live:
            verdict = "ok" if outcome["passed"] else "FAILED: " + "; ".join(outcome["failures"])
            print(f"[{self._count}/{self._total}] {outcome['name']}: {verdict} ({self._sim_s / 3600:.2f} "
                  f"simulated h, {self._failed} failed so far)", file=sys.stderr, flush=True)
