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
