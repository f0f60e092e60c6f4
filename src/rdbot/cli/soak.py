"""`rdbot scenario soak`: its options, checked in one line each, over rdbot.run.soak."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError
from rdbot.cli.options import add_site


def add_verb(verbs: Any) -> None:
    """Add `rdbot scenario soak` to the `scenario` command's verbs."""
    soak = verbs.add_parser(
        "soak", help="the real-time stack under seeded faults for M minutes; check its invariants",
        description="Run rdbot brain, rdbot base and a null-modem in real time with a ward ordering and "
        "typing codes, inject faults on a seeded schedule, and exit 0 only if every invariant held "
        "(docs/soak.md).",
    )
    add_site(soak)
    soak.add_argument("--minutes", type=float, default=3.0, help="minutes of faults (default %(default)s)")
    soak.add_argument("--kill-every", type=float, default=60.0, metavar="S",
                      help="mean seconds between two kill -9 of the brain worker (default %(default)s)")
    soak.add_argument("--seed", type=int, default=0, help="seed of the fault schedule (default 0)")
    soak.add_argument("--speed", type=float, default=2.0, help="the base's simulated speed (default 2)")
    soak.add_argument("--data", type=Path, default=None, metavar="DIR",
                      help="keep the store and the logs in this new folder (default: a temporary one)")
    soak.add_argument("--json", type=Path, default=None, metavar="PATH",
                      help="also write the summary as JSON here")
    soak.set_defaults(run=_soak)


def _soak(args: argparse.Namespace) -> int:
    from rdbot.run.soak import SoakOptions, run_soak
    from rdbot.sites import SiteError, resolve_site

    positive = (("--minutes", args.minutes), ("--kill-every", args.kill_every), ("--speed", args.speed))
    for option, value in positive:
        if not (math.isfinite(value) and value > 0):
            raise CliError(f"{option} must be a positive number, got {value}")
    if args.seed < 0:
        raise CliError(f"--seed must be 0 or more, got {args.seed}")
    if args.data is not None and args.data.exists() and (not args.data.is_dir() or any(args.data.iterdir())):
        raise CliError(f"--data {args.data} is not an empty folder: give a new one (a soak starts afresh)")
    if args.json is not None and not (args.json.parent.is_dir() and os.access(args.json.parent, os.W_OK)):
        raise CliError(f"--json {args.json}: cannot write in {args.json.parent}: choose another path")
    try:
        site = resolve_site(args.site)
    except (SiteError, OSError, ValueError) as exc:
        raise CliError(str(exc)) from None
    options = SoakOptions(minutes=args.minutes, kill_every_s=args.kill_every, seed=args.seed,
                          speed=args.speed, site=args.site, folder=args.data)
    return run_soak(site, options, lambda text: print(text, flush=True), args.json)
