"""What the run commands add to record: `--record`, `--foxglove` and `--report` options, their
checks, and starting a recorder (rdbot.record.recorder) on what they ask for.

The commands (`rdbot sim`, `rdbot scenario run`, `rdbot brain`) call `add_options` on their parser,
`check` before any work and `start` once their brain exists; the recording itself is rdbot.record's.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError

FOXGLOVE_PORT = 8765  # Foxglove's usual WebSocket port
_LOOPBACK = ("127.0.0.1", "::1", "localhost")


def add_options(parser: argparse.ArgumentParser, *, folder: bool = False, live: bool = True,
                report: bool = False) -> None:
    """`--record` (a file, or with `folder` a folder of rotating files), `--foxglove [PORT]`, `--report`."""
    if folder:
        parser.add_argument("--record", type=Path, default=None, metavar="DIR",
                            help="record to rotating MCAP files in DIR (oldest deleted first; see "
                            "--record-limits)")
        parser.add_argument("--record-limits", default="100,2000,60,500",
                            metavar="FILE_MB,TOTAL_MB,MIN,FREE_MB",
                            help="a new file every FILE_MB or MIN minutes, at most TOTAL_MB in DIR, FREE_MB "
                            "always left free on the disk (default %(default)s)")
    else:
        parser.add_argument("--record", type=Path, default=None, metavar="FILE.mcap",
                            help="record the run to an MCAP file (Foxglove opens it: docs/recording.md)")
    parser.add_argument("--record-camera-hz", type=float, default=2.0, metavar="HZ",
                        help="record at most HZ camera pictures a second (of the run's clock): the frames "
                        "of --camera frames, or those posted to /camera/frame (default %(default)s)")
    if report:
        parser.add_argument("--report", type=Path, default=None, metavar="DIR",
                            help="write DIR/index.html, one page with the run in pictures (and its summary)")
    if live:
        parser.add_argument("--foxglove", type=int, nargs="?", const=FOXGLOVE_PORT, default=None,
                            metavar="PORT",
                            help=f"serve a live Foxglove view on PORT (default {FOXGLOVE_PORT}; 0: any free)")
        parser.add_argument("--foxglove-host", default="127.0.0.1", metavar="HOST",
                            help="address of the live view (default 127.0.0.1: this machine only)")


def check(args: argparse.Namespace) -> None:
    """Refuse, before any work, a --record or --foxglove that cannot be served."""
    record: Path | None = args.record
    if record is not None and hasattr(args, "record_limits"):
        limits(args.record_limits)
        if record.exists() and not record.is_dir():
            raise CliError(f"--record {record} is a file: give a folder (it is created if missing)")
    elif record is not None:
        if record.is_dir():
            raise CliError(f"--record {record} is a folder: give a file path, e.g. run.mcap")
        if not record.parent.is_dir():
            raise CliError(f"--record {record}: no folder {record.parent}: create it or choose another path")
    report: Path | None = getattr(args, "report", None)
    if report is not None and report.exists() and not report.is_dir():
        raise CliError(f"--report {report} is a file: give a folder (it is created if missing)")
    hz = getattr(args, "record_camera_hz", None)
    if hz is not None and not (math.isfinite(hz) and hz > 0):
        raise CliError(f"--record-camera-hz must be a positive number of pictures a second, got {hz}")
    port = getattr(args, "foxglove", None)
    if port is not None and not 0 <= port < 65536:
        raise CliError(f"--foxglove must be a port 0-65535, got {port}")


def limits(text: str) -> Any:
    """The `--record-limits` value as `sinks.Limits`; a one-line CliError naming what is wrong."""
    from rdbot.record.sinks import MB, Limits

    parts = text.split(",")
    try:
        file_mb, total_mb, minutes, free_mb = (float(p) for p in parts)
        return Limits(file_bytes=int(file_mb * MB), total_bytes=int(total_mb * MB), file_s=minutes * 60.0,
                      min_free_bytes=int(free_mb * MB))
    except ValueError as exc:
        why = exc if len(parts) == 4 else "expected four numbers"
        raise CliError(f"--record-limits {text!r}: {why} (FILE_MB,TOTAL_MB,MINUTES,FREE_MB, "
                       "e.g. 100,2000,60,500)") from None


def recording_path(args: argparse.Namespace, scratch: Path) -> Path | None:
    """Where a scenario records: --record, or a scratch file when only --report asks for a recording."""
    if args.record is None and getattr(args, "report", None) is not None:
        return scratch / "run.mcap"
    return args.record


def start(recorder: Any, args: argparse.Namespace, say: Callable[[str], None],
          record: Path | None = None) -> Any:
    """Point `recorder` at the --record sink (or `record`) and the --foxglove server of `args`."""
    from rdbot.record.sinks import FileSink, RotatingSink

    record = record or args.record
    if getattr(args, "record_camera_hz", None) is not None:
        recorder.camera_rate(args.record_camera_hz)
    if record is not None:
        folder = hasattr(args, "record_limits")
        sink = RotatingSink(record, limits(args.record_limits)) if folder else FileSink(record)
        try:
            recorder.record_to(sink)
            say(f"recording to {record}" + (" (rotating files)" if folder else ""))
        except OSError as exc:
            if not folder:  # a run the user asked to record: say so and stop
                raise CliError(f"cannot record to {record}: {exc.strerror or exc}") from None
            recorder.stop(f"recording stopped: {exc}")  # the robot: it works on, staff are told
    port = getattr(args, "foxglove", None)
    if port is not None:
        host = args.foxglove_host
        try:
            bound = recorder.serve(host, port)
        except Exception as exc:
            recorder.close()
            raise CliError(f"--foxglove: cannot serve on {host}:{port}: {exc}") from None
        where = "this machine only" if host in _LOOPBACK else "OPEN TO THE NETWORK: staff only"
        say(f"Foxglove live view: ws://{host}:{bound} ({where}; --foxglove-host to change)")
    return recorder


def report(args: argparse.Namespace, site: Any, record: Path, summary: dict[str, Any]) -> None:
    """Write the --report page from the scenario's recording; say where."""
    from rdbot.cli.replay import open_recording
    from rdbot.record.report import write_report

    try:
        index = write_report(args.report, site, open_recording(record), summary)
    except OSError as exc:
        raise CliError(f"cannot write --report {args.report}: {exc.strerror or exc}") from None
    print(f"report: {index}")
