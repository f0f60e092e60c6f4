"""`rdbot map markers`, `rdbot camera [board | calibrate]`: printable markers, a camera on the brain's
computer, and its calibration. Heavy imports (OpenCV) wait until a command runs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rdbot.cli import CliError


def add_markers_command(map_commands: Any) -> None:
    """Add `rdbot map markers` to the `rdbot map` commands."""
    markers = map_commands.add_parser(
        "markers", help="print a site's ArUco markers at true size on A4 (PDF)",
        description="Write a PDF of the site's markers, each at its true marker_side_m with its quiet "
        "zone, id, label, the wall it goes on and a 100 mm scale bar. Print at actual size (100 %%).",
    )
    markers.add_argument("site", metavar="SITE", help="a site file, or the name of a shipped site (floor-f)")
    markers.add_argument("-o", "--output", type=Path, required=True, metavar="PDF", help="the PDF to write")
    markers.add_argument("--ids", default=None, metavar="IDS", help="only these marker ids, e.g. 29,201")
    markers.add_argument("--dpi", type=int, default=300, help="resolution of the pages (default %(default)s)")
    markers.set_defaults(run=_run_markers)


def _run_markers(args: argparse.Namespace) -> int:
    from rdbot.sites import SiteError, resolve_site
    from rdbot.vision.sheets import SheetError, facing_words, sheet_pages, write_pdf

    if not 72 <= args.dpi <= 1200:
        raise CliError(f"--dpi must be from 72 to 1200, got {args.dpi}")
    try:
        site = resolve_site(args.site)
    except SiteError as exc:
        raise CliError(str(exc)) from None
    chosen = sorted(site.markers)
    if args.ids is not None:
        try:
            chosen = [int(part) for part in args.ids.split(",") if part.strip()]
        except ValueError:
            raise CliError(f"--ids: expected marker ids separated by commas, e.g. 29,201; "
                           f"got {args.ids!r}") from None
        unknown = [i for i in chosen if i not in site.markers]
        if unknown or not chosen:
            raise CliError(f"--ids: no marker {unknown[0] if unknown else args.ids!r} in site {site.name} "
                           f"(it has {', '.join(map(str, sorted(site.markers)))})")
    markers = [(i, site.markers[i].label, facing_words(site.markers[i].facing)) for i in chosen]
    try:
        pages = sheet_pages(markers, site.marker_side_m, args.dpi)
        write_pdf(pages, args.output, args.dpi)
    except SheetError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"{args.output}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {args.output}: {len(markers)} markers of site {site.name} on {len(pages)} A4 pages, "
          f"black squares {site.marker_side_m * 1000:.0f} mm; print at actual size (100 %) and check "
          "the 100 mm bar with a ruler")
    return 0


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
