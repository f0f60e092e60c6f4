"""`rdbot replay`: replay a recording on a fresh brain and compare its commands, or cut a piece of it."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError


def register(subparsers: Any) -> None:
    """Add `rdbot replay`."""
    replay = subparsers.add_parser(
        "replay", help="replay a recording (.mcap) on a fresh brain: identical, or where it diverges",
        description="Feed a fresh brain the recorded clock, telemetry, detections and requests, tick by "
        "tick, and compare the commands it sends with the recorded ones. Prints `identical` (exit 0) or "
        "the first divergence: when, expected, got, and the brain's state there (exit 1). A recording of "
        "another site or wire is refused (exit 2). With --extract, cut a piece instead.",
    )
    replay.add_argument("file", type=Path, metavar="FILE.mcap", help="a recording (rdbot ... --record)")
    replay.add_argument("--site", default=None,
                        help="the site file or shipped name (default: the one the recording names)")
    replay.add_argument("--extract", nargs=2, type=float, metavar=("T0", "T1"), default=None,
                        help="write the piece from T0 to T1 s into the recording to -o (the brain's inputs "
                        "are kept from the start, so the piece replays)")
    replay.add_argument("-o", "--output", type=Path, default=None, metavar="CASE.mcap",
                        help="where --extract writes")
    replay.set_defaults(run=_replay)


def warn(text: str) -> None:
    """A one-line warning on stderr."""
    print(f"rdbot: warning: {text}", file=sys.stderr, flush=True)


def open_recording(path: Path, topics: Any = None) -> Any:
    """The recording at `path` (a CliError if it is none), warning in one line about any damage."""
    from rdbot.record.reader import RecordingError, read

    try:
        recording = read(path, topics)
    except RecordingError as exc:
        raise CliError(str(exc)) from None
    if recording.damage is not None:
        warn(recording.damage)
    return recording


def _replay(args: argparse.Namespace) -> int:
    from rdbot.cli.options import site_arg
    from rdbot.record import replay as rp
    from rdbot.record.topics import METADATA

    if args.extract is not None:
        t0, t1 = args.extract
        if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
            raise CliError(f"--extract T0 T1 must be seconds with 0 <= T0 < T1, got {t0:g} {t1:g}")
        if args.output is None:
            raise CliError("--extract needs -o CASE.mcap, the file to write the piece to")
    elif args.output is not None:
        raise CliError("-o is for --extract T0 T1: give both, or neither to replay")
    recording = open_recording(args.file)
    if args.extract is not None:
        try:
            written = rp.extract(recording, *args.extract, args.output)
        except OSError as exc:
            raise CliError(f"cannot write -o {args.output}: {exc.strerror or exc}") from None
        print(f"wrote {written} messages ({args.extract[0]:g} s to {args.extract[1]:g} s) to {args.output}")
        return 0
    name = args.site or recording.metadata.get(METADATA, {}).get("site")
    if name is None:
        raise CliError(f"{args.file} names no site (not an R.D recording?): give --site")
    site = site_arg(name)
    try:
        result = rp.replay(recording, site)
    except rp.ReplayError as exc:
        raise CliError(str(exc)) from None
    print(rp.describe(result))
    return 0 if result.identical else 1
