"""`rdbot map import | render | markers`: a scanned plan to map.bin, a site drawn as a PNG for its
builder, and its markers to print."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from rdbot.cli.errors import CliError

if TYPE_CHECKING:
    from rdbot.sites import Site

# The scanner's and the renderer's defaults (checked by tests/web/test_web_startup.py), written
# here so that `rdbot --help` does not import numpy and Pillow for two numbers.
_THRESHOLD = 128
_PIXELS_PER_METER = 30.0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `rdbot map import`, `rdbot map render` and `rdbot map markers`."""
    parser = subparsers.add_parser(
        "map", help="import a scanned floor plan as map.bin; draw a site as a PNG",
        description="Floor plans: turn a scanned plan into map.bin, or draw a site to check it.",
    )
    commands = parser.add_subparsers(title="map commands", metavar="MAP_COMMAND", required=True)

    imp = commands.add_parser(
        "import", help="a floor-plan picture (PNG, JPEG...) to map.bin: dark pixels are walls",
        description="Write the map.bin of a scanned floor plan (SPEC §3): pixels darker than the "
        "threshold are walls, transparent ones floor. The scale goes into the site file, not map.bin.",
    )
    imp.add_argument("image", type=Path, metavar="PLAN", help="the floor-plan picture")
    imp.add_argument(
        "--meters-per-pixel", type=float, required=True, metavar="M",
        help="the picture's scale in metres per pixel, e.g. 0.007378",
    )
    imp.add_argument("-o", "--output", type=Path, required=True, metavar="MAP_BIN", help="map.bin to write")
    imp.add_argument(
        "--threshold", type=int, default=_THRESHOLD, metavar="T",
        help=f"grey level (1-255) below which a pixel is a wall (default {_THRESHOLD})",
    )
    imp.set_defaults(run=_run_import)

    render = commands.add_parser(
        "render", help="draw a site: walls, rooms, markers with their ids, optionally a planned path",
        description="Draw a site as a PNG so its builder can check it: walls, rooms, markers (kitchen "
        "green, rooms blue, corridor waypoints orange, each with its id), and a planned path.",
    )
    render.add_argument("site", metavar="SITE", help="a site file, or the name of a shipped site (floor-f)")
    render.add_argument("-o", "--output", type=Path, required=True, metavar="PNG", help="picture to write")
    render.add_argument(
        "--path", metavar="FROM:TO",
        help="plan and draw a path between two places: room names, 'kitchen' or marker ids (F-024:kitchen)",
    )
    render.add_argument(
        "--scale", type=float, default=_PIXELS_PER_METER, metavar="S",
        help=f"picture pixels per metre (default {_PIXELS_PER_METER:g})",
    )
    render.set_defaults(run=_run_render)
    _add_markers_command(commands)


def _add_markers_command(map_commands: argparse._SubParsersAction) -> None:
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


def _run_import(args: argparse.Namespace) -> int:
    from PIL import Image, UnidentifiedImageError

    from rdbot.nav.grid import CELL_SIZE_M, CoarseGrid
    from rdbot.nav.mapbin import write_map
    from rdbot.sites.scan import walls_from_image

    scale = args.meters_per_pixel
    if not (math.isfinite(scale) and scale > 0):
        raise CliError(f"--meters-per-pixel must be a positive number of metres, got {scale}")
    if not 1 <= args.threshold <= 255:
        raise CliError(f"--threshold must be a grey level from 1 to 255, got {args.threshold}")
    try:
        with Image.open(args.image) as image:
            walls = walls_from_image(image, args.threshold)
    except FileNotFoundError:
        raise CliError(f"{args.image}: no such file") from None
    except UnidentifiedImageError:
        raise CliError(f"{args.image}: not a picture Pillow can read (PNG, JPEG, TIFF, BMP...)") from None
    except OSError as exc:
        raise CliError(f"{args.image}: cannot read the picture: {exc}") from None
    try:
        write_map(args.output, walls)
    except OSError as exc:
        raise CliError(f"{args.output}: cannot write: {exc.strerror or exc}") from None
    height, width = walls.shape
    print(
        f"wrote {args.output}: {width} x {height} pixels, {width * scale:.2f} m x {height * scale:.2f} m, "
        f"{100 * walls.mean():.1f} % wall"
    )
    try:
        grid = CoarseGrid.from_walls(walls, scale, CELL_SIZE_M, 0.0)
    except ValueError as exc:
        print(f"note: {exc}")
    else:
        rows, cols = grid.shape
        print(f"coarse grid: {rows} x {cols} = {rows * cols:,} cells of {grid.cell_size_m:.4f} m")
    if walls.all() or not walls.any():
        print(f"note: the picture is all {'wall' if walls.any() else 'floor'}: try another --threshold")
    return 0


def _run_render(args: argparse.Namespace) -> int:
    from rdbot.sites import SiteError, resolve_site
    from rdbot.sites.render import render_site

    if not (math.isfinite(args.scale) and args.scale > 0):
        raise CliError(f"--scale must be a positive number of picture pixels per metre, got {args.scale}")
    try:
        site = resolve_site(args.site)
    except SiteError as exc:
        raise CliError(str(exc)) from None
    path: list[tuple[float, float]] = []
    if args.path is not None:
        path = _planned_path(site, args.path)
    image = render_site(site, args.scale, path)
    try:
        image.save(args.output, format="PNG")
    except OSError as exc:
        raise CliError(f"{args.output}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {args.output}: {image.width} x {image.height} pixels of site {site.name}")
    if path:
        length = sum(math.dist(a, b) for a, b in zip(path, path[1:], strict=False))
        print(f"path {args.path}: {len(path)} points, {length:.1f} m")
    return 0


def _planned_path(site: Site, spec: str) -> list[tuple[float, float]]:
    """The planned path of `--path FROM:TO` (rdbot.sites.render.planned_path); a one-line CliError if none."""
    from rdbot.nav import NoPath
    from rdbot.sites import UnknownPlace
    from rdbot.sites.render import planned_path

    origin, _, destination = spec.partition(":")
    if not origin or not destination:
        raise CliError(f"--path: expected FROM:TO, e.g. F-024:kitchen, got {spec!r}")
    try:
        return planned_path(site, origin, destination)
    except UnknownPlace as exc:
        raise CliError(f"--path: {exc}") from None
    except (NoPath, ValueError) as exc:
        raise CliError(f"--path {spec}: no path: {exc}") from None
