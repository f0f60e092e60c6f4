"""`rdbot base-sim`: drive the base controller in the simulated hospital from a script, no brain.

    rdbot base-sim --site floor-f --script "0:FWD 0, 10:RIGHT 90, 12:FWD 0" --duration 30 --json run.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from rdbot.cli.errors import CliError
from rdbot.geometry import Pose


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `rdbot base-sim`."""
    parser = subparsers.add_parser(
        "base-sim", help="drive the base in the simulated hospital from a command script (no brain)",
        description="Feed scripted commands over the simulated serial line into the real base controller, "
        "with the robot in the simulated hospital, and print what happened: distance, true pose vs "
        "odometry, collisions and the closest approach. Script times count from when the base is "
        "ready (after its gyro calibration); heartbeats keep its watchdog fed.",
    )
    parser.add_argument("--site", default="floor-f", help="shipped site name or site file (default floor-f)")
    parser.add_argument(
        "--script", required=True,
        help='commands as "TIME:ACTION [ARG], ...", e.g. "0:FWD 0, 10:RIGHT 90, 12:FWD 0" (seconds)',
    )
    parser.add_argument("--duration", type=float, default=30.0, metavar="S",
                        help="seconds to run after the base is ready (default %(default)s)")
    parser.add_argument("--seed", type=int, help="noise seed (default: the site's [sim] seed, else 0)")
    parser.add_argument("--people", type=int, help="pedestrians (default: the site's [sim] people, else 6)")
    parser.add_argument("--start", help="start pose X,Y,ANGLE_DEG (default: facing the kitchen marker)")
    parser.add_argument("--step-ms", type=float, default=5.0, help="simulation step, ms, <= 10 (default 5)")
    parser.add_argument("--faults", default="",
                        help='line faults, e.g. "drop=0.01,flip=0.001,cut=30+5" (default: none)')
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write summary and samples here")
    parser.set_defaults(run=_run)


def _start(text: str | None) -> Pose | None:
    if text is None:
        return None
    try:
        x, y, angle = (float(part) for part in text.split(","))
    except ValueError:
        raise CliError(f"--start must be X,Y,ANGLE_DEG in metres and degrees, got {text!r}") from None
    return Pose(x, y, math.radians(angle))


def _run(args: argparse.Namespace) -> int:
    from rdbot.base.config import BaseConfig
    from rdbot.base.controller import BaseController
    from rdbot.protocol import parse_faults
    from rdbot.sim.drive import drive_base, parse_script
    from rdbot.sim.site import world_from_site
    from rdbot.sites import SiteError, resolve_site

    try:
        script = parse_script(args.script)
    except ValueError as exc:
        raise CliError(f"--script: {exc}") from None
    try:
        faults = parse_faults(args.faults)
    except ValueError as exc:
        raise CliError(f"--faults: {exc}") from None
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise CliError(f"--duration must be a positive number of seconds, got {args.duration}")
    if not 0 < args.step_ms <= 10:
        raise CliError(f"--step-ms must be in (0, 10], got {args.step_ms}")
    try:
        site = resolve_site(args.site)
        world = world_from_site(site, seed=args.seed, people=args.people, start=_start(args.start))
        controller = BaseController(BaseConfig.from_settings(site.base_settings))
    except (SiteError, ValueError) as exc:
        raise CliError(str(exc).replace("\n", "; ")) from None
    run = drive_base(world, controller, script, args.duration, step_s=args.step_ms / 1000, faults=faults)
    summary = {"site": site.name, **run.summary()}
    _print(summary)
    if args.json is not None:
        record = {**summary, "samples": [
            {"time_s": round(s.time_s - run.start_s, 3), "telemetry": dataclasses.asdict(s.telemetry),
             "truth": [s.truth.x, s.truth.y, s.truth.theta], "odometry": [s.odometry.x, s.odometry.y,
                                                                          s.odometry.theta]}
            for s in run.samples
        ]}
        try:
            args.json.write_text(json.dumps(record) + "\n")
        except OSError as exc:
            raise CliError(f"cannot write --json {args.json}: {exc.strerror}") from None
    return 0


def _print(summary: dict) -> None:
    truth, odo = summary["final_truth"], summary["final_odometry"]
    out = sys.stdout
    out.write(f"site {summary['site']}: {summary['duration_s']} s simulated, "
              f"{summary['telemetry_packets']} telemetry packets\n")
    out.write(f"distance: {summary['distance_m']} m true, {summary['odometry_distance_m']} m by odometry\n")
    out.write(f"final pose: true ({truth['x']}, {truth['y']}) m {truth['angle_deg']} deg; "
              f"odometry ({odo['x']}, {odo['y']}) m {odo['angle_deg']} deg; "
              f"error {summary['odometry_error_m']} m, {summary['odometry_error_deg']} deg\n")
    collisions = summary["collisions"]
    out.write(f"collisions: {len(collisions)}\n")
    for c in collisions:
        out.write(f"  at {c['time_s']} s: {c['what']} at ({c['x']}, {c['y']}) m\n")
    out.write(f"min clearance: {summary['min_clearance_m']} m; "
              f"obstacle stops: {summary['obstacle_events']}\n")
