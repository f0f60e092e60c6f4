"""`rdbot camera [board | calibrate]`: a camera on the brain's computer, and its calibration; the
`--camera-file` option of the serving commands. Heavy imports (OpenCV) wait until a command runs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError


def register(subparsers: Any) -> None:
    """Add `rdbot camera` (with `board` and `calibrate`)."""
    camera = subparsers.add_parser(
        "camera", help="a camera on the brain's computer: see markers, print a board, calibrate",
        description="Read frames from a camera (or a video file, or a folder of images), find the "
        "site's ArUco markers and print them; with --brain-url, post each frame to a running brain as "
        "the phone page does. `rdbot camera board` prints a calibration board, `rdbot camera "
        "calibrate` calibrates from photos of it.",
    )
    camera.add_argument("--device", default="0", help="a camera number, a video file or an image folder "
                        "(default %(default)s)")
    camera.add_argument("--rate", type=float, default=5.0, metavar="HZ",
                        help="frames per second at most (default %(default)s)")
    camera.add_argument("--frames", type=int, default=None, metavar="N", help="stop after N frames")
    camera.add_argument("--site", default="floor-f",
                        help="the site whose markers to look for (its marker_side_m; default %(default)s)")
    add_camera_file_option(camera)
    camera.add_argument("--brain-url", default=None, metavar="URL",
                        help="post each frame to this brain's POST /camera/frame, e.g. https://robot:8080")
    camera.add_argument("--camera-token", default=None, help="the camera token (`rdbot users camera-token`)")
    camera.set_defaults(run=_run_camera)
    verbs = camera.add_subparsers(title="camera commands", metavar="CAMERA_COMMAND")
    board = verbs.add_parser("board", help="print the ChArUco calibration board on A4 (PDF)",
                             description="Write the calibration board at true size on A4.")
    board.add_argument("-o", "--output", type=Path, required=True, metavar="PDF", help="the PDF to write")
    board.set_defaults(run=_run_board)
    calibrate = verbs.add_parser(
        "calibrate", help="calibrate the camera from photos of the board",
        description="Find the camera's focal lengths, centre and distortion from photos of the board "
        "(`rdbot camera board`); print the RMS reprojection error; write the calibration file.")
    calibrate.add_argument("photos", nargs="+", type=Path, metavar="PHOTO", help="photos of the board")
    calibrate.add_argument("-o", "--output", type=Path, required=True, metavar="TOML",
                           help="the calibration file to write")
    calibrate.set_defaults(run=_run_calibrate)


def add_camera_file_option(parser: argparse.ArgumentParser) -> None:
    """`--camera-file TOML`: the camera's calibration (default: a 60° pinhole)."""
    parser.add_argument("--camera-file", type=Path, default=None, metavar="TOML",
                        help="the camera's calibration (`rdbot camera calibrate`); default a 60° pinhole")


def load_camera_file(path: Path | None) -> Any:
    """The CameraModel of `--camera-file` (None: the default pinhole); CliError naming the field."""
    from rdbot.vision.camera import CameraError, load_camera

    if path is None:
        return None
    try:
        return load_camera(path)
    except CameraError as exc:
        raise CliError(str(exc)) from None


def _run_camera(args: argparse.Namespace) -> int:
    from rdbot.sites import SiteError, resolve_site
    from rdbot.vision.feed import Feed, FeedError
    from rdbot.vision.source import SourceError, open_source

    if not 0 < args.rate <= 100:
        raise CliError(f"--rate must be above 0 and at most 100 frames per second, got {args.rate}")
    try:
        site = resolve_site(args.site)
        frames = open_source(args.device)
    except (SiteError, SourceError) as exc:
        raise CliError(str(exc)) from None
    feed = Feed(site, load_camera_file(args.camera_file), args.brain_url, args.camera_token)
    try:
        count = feed.run(frames, args.rate, args.frames, print)
    except (SourceError, FeedError) as exc:
        raise CliError(str(exc)) from None
    print(f"{count} frames, {feed.sighted} with a marker")
    return 0


def _run_board(args: argparse.Namespace) -> int:
    from rdbot.vision.board import board_page
    from rdbot.vision.sheets import write_pdf

    try:
        write_pdf([board_page()], args.output)
    except OSError as exc:
        raise CliError(f"{args.output}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {args.output}: the calibration board on A4; print at actual size (100 %), "
          "photograph it and run `rdbot camera calibrate PHOTOS... -o camera.toml`")
    return 0


def _run_calibrate(args: argparse.Namespace) -> int:
    from rdbot.vision.board import CalibrationError, calibrate
    from rdbot.vision.source import SourceError, read_image

    try:
        result = calibrate(read_image(path) for path in args.photos)
    except (CalibrationError, SourceError) as exc:
        raise CliError(str(exc)) from None
    camera = result.camera
    try:
        args.output.write_text(camera.to_toml(), encoding="utf-8")
    except OSError as exc:
        raise CliError(f"{args.output}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {args.output}: {camera.width}×{camera.height}, fx {camera.fx:.1f} fy {camera.fy:.1f} px, "
          f"centre ({camera.cx:.1f}, {camera.cy:.1f}), {camera.hfov_deg:.1f}° across; "
          f"RMS reprojection error {result.rms_px:.3f} px over {result.views} photos")
    if result.rms_px > 1.0:
        print("note: an RMS error above 1 px is poor: retake sharper photos of a flat board")
    return 0
