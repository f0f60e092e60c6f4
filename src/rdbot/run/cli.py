"""`rdbot scenario run`: a seeded simulated run to completion, with its summary."""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from rdbot.cli import CliError

DEFAULT_ORDERS = "F-032,F-024,F-041"


def register(subparsers: Any) -> None:
    """Add `rdbot scenario`."""
    scenario = subparsers.add_parser("scenario", help="run simulated scenarios headless and measure them")
    verbs = scenario.add_subparsers(title="verbs", metavar="VERB", required=True)
    run = verbs.add_parser(
        "run",
        help="run one seeded scenario to completion and print its summary",
        description="Simulate the robot, the base and the brain in virtual time until every order is "
        "delivered or failed and the robot is home; print deliveries, safety, localisation and speed.",
    )
    run.add_argument("--site", default="floor-f", help="a site file or a shipped site name (floor-f)")
    run.add_argument("--seed", type=int, default=0, help="seed of every noise source (default 0)")
    run.add_argument("--orders", default=DEFAULT_ORDERS, help=f"rooms, in order ({DEFAULT_ORDERS})")
    run.add_argument("--people", type=int, default=0, help="pedestrians walking the corridors")
    run.add_argument("--trolleys", type=int, default=0, help="trolleys parked in corridors, off the map")
    run.add_argument("--faults", default="", help='link faults, e.g. "drop=0.01,flip=0.001,cut=60+5"')
    run.add_argument("--battery", type=float, default=None, help="battery charge at the start, percent")
    run.add_argument("--max-sim-s", type=float, default=None, help="give up after this many simulated s")
    run.add_argument("--data", type=Path, default=None, help="keep the store here (default: a temp dir)")
    run.add_argument("--json", type=Path, default=None, help="also write the summary as JSON here")
    run.set_defaults(run=_run)


def _run(args: argparse.Namespace) -> int:
    from rdbot.protocol import parse_faults
    from rdbot.run import scenario
    from rdbot.run.lockstep import SimOptions, parked_trolleys
    from rdbot.sites import SiteError, resolve_site

    for name in ("people", "trolleys"):
        if getattr(args, name) < 0:
            raise CliError(f"--{name} must be 0 or more, got {getattr(args, name)}")
    try:
        site = resolve_site(args.site)
    except (SiteError, OSError, ValueError) as exc:
        raise CliError(str(exc)) from None
    rooms = tuple(r.strip() for r in args.orders.split(",") if r.strip())
    unknown = [r for r in rooms if r not in site.rooms]
    if unknown:
        known = ", ".join(site.rooms)
        raise CliError(f"--orders: unknown room(s) {', '.join(unknown)}; {site.name} has {known}")
    try:
        faults = parse_faults(args.faults)
    except ValueError as exc:
        raise CliError(f"--faults: {exc}") from None
    rng = np.random.default_rng(np.random.SeedSequence(args.seed).spawn(3)[2])
    home = site.markers[site.kitchen_marker].pose
    options = SimOptions(
        seed=args.seed, people=args.people, obstacles=parked_trolleys(site, args.trolleys, rng, (home,)),
        faults=faults, orders=rooms, battery_pct=args.battery,
    )
    with tempfile.TemporaryDirectory(prefix="rdbot-scenario-") as tmp:
        sim = scenario.simulation(site, args.data or Path(tmp), options)
        try:
            bar = _bar if sys.stderr.isatty() else None
            result = scenario.run(sim, max_sim_s=args.max_sim_s, progress=bar)
        finally:
            sim.close()
    if sys.stderr.isatty():
        print("\r" + " " * 60 + "\r", end="", file=sys.stderr)
    print(scenario.format_summary(result))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["failed"] == 0 and result["collisions"] == 0 else 1


def _bar(done: float, total: float) -> None:
    width = 30
    filled = int(width * min(1.0, done / total)) if total else width
    line = f"\r[{'#' * filled}{'.' * (width - filled)}] {done:6.0f} s simulated"
    print(line, end="", file=sys.stderr, flush=True)
