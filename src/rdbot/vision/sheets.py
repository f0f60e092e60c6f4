"""Printable marker sheets: each marker of a site at its true size on A4, as a PDF (Pillow writes it).

Each marker has its white quiet zone (a sixth of its side at least, as the detector needs), its id
in large type, its label, the wall it goes on, and a 100 mm scale bar to check with a ruler that
the printer did not resize the page ("actual size", not "fit to page"). Markers small enough share
a page.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from rdbot.vision.aruco import DICTIONARY

A4_MM = (210.0, 297.0)
MARGIN_MM = 5.0
MIN_QUIET_MM = 5.0
_TEXT_MM = 26.0  # below each marker: id, label, wall, size, scale bar
_TEXT_WIDTH_MM = 98.0  # the widest text line (and so the narrowest cell)
_COMPASS = {0: "east", 90: "south", 180: "west", -90: "north", -180: "west"}


class SheetError(ValueError):
    """A marker that cannot be printed as asked (too large for the page)."""


def facing_words(facing: float) -> str:
    """Where a marker's face points, in the site file's words ("south") or in degrees."""
    degrees = math.degrees(math.remainder(facing, math.tau))
    for angle, name in _COMPASS.items():
        if abs(degrees - angle) < 0.5:
            return name
    return f"{degrees:.0f}° (clockwise from east)"


def marker_square(marker_id: int, side_px: int) -> Image.Image:
    """The marker's black square, `side_px` across, cells rounded to whole pixels (no resampling blur)."""
    cells = cv2.aruco.generateImageMarker(DICTIONARY, marker_id, 6, borderBits=1)
    edges = np.round(np.linspace(0, side_px, 7)).astype(int)
    index = np.searchsorted(edges[1:], np.arange(side_px), side="right")
    return Image.fromarray(np.ascontiguousarray(cells[np.ix_(index, index)]))


def sheet_pages(
    markers: Sequence[tuple[int, str, str]], side_m: float, dpi: int = 300
) -> list[Image.Image]:
    """A4 pages (white, `dpi`) showing each (id, label, wall) marker with a `side_m` black square."""
    px = dpi / 25.4  # pixels per millimetre
    side_mm = side_m * 1000
    quiet_mm = max(MIN_QUIET_MM, side_mm / 6)
    cell_w, cell_h = max(side_mm + 2 * quiet_mm, _TEXT_WIDTH_MM), side_mm + 2 * quiet_mm + _TEXT_MM
    usable_w, usable_h = A4_MM[0] - 2 * MARGIN_MM, A4_MM[1] - 2 * MARGIN_MM
    if cell_w > usable_w + 1e-9 or cell_h > usable_h + 1e-9:
        raise SheetError(f"marker_side_m {side_m}: a {side_mm:.0f} mm marker with its quiet zone and "
                         f"text does not fit on A4 (at most {usable_w - 2 * MIN_QUIET_MM:.0f} mm)")
    columns, rows = int(usable_w // cell_w), int(usable_h // cell_h)
    per_page = columns * rows
    pages = []
    for start in range(0, len(markers), per_page):
        page = Image.new("L", (round(A4_MM[0] * px), round(A4_MM[1] * px)), 255)
        draw = ImageDraw.Draw(page)
        for k, (marker_id, label, wall) in enumerate(markers[start:start + per_page]):
            row, col = divmod(k, columns)
            left = MARGIN_MM + (usable_w - columns * cell_w) / 2 + col * cell_w
            top = MARGIN_MM + (usable_h - rows * cell_h) / 2 + row * cell_h
            _draw_one(page, draw, px, (left, top, cell_w), side_mm, quiet_mm, (marker_id, label, wall))
        pages.append(page)
    return pages


def _draw_one(page: Image.Image, draw: ImageDraw.ImageDraw, px: float, cell: tuple[float, float, float],
              side_mm: float, quiet_mm: float, marker: tuple[int, str, str]) -> None:
    """One marker in the cell (left, top, width in mm): the paper square centred, the text below."""
    left, top, cell_w = cell
    marker_id, label, wall = marker
    width = side_mm + 2 * quiet_mm
    paper = left + (cell_w - width) / 2
    draw.rectangle([round(paper * px), round(top * px), round((paper + width) * px) - 1,
                    round((top + width) * px) - 1], outline=200, width=max(1, round(0.2 * px)))  # cut line
    side_px = round(side_mm * px)
    corner = (round((paper + quiet_mm) * px), round((top + quiet_mm) * px))
    page.paste(marker_square(marker_id, side_px), corner)
    y = top + width + 2
    big, small = ImageFont.load_default(size=round(9 * px)), ImageFont.load_default(size=round(3.2 * px))
    draw.text((left * px, y * px), str(marker_id), fill=0, font=big)
    lines = [label, f"wall: faces {wall}", f"black square {side_mm:.0f} mm - print at actual size (100 %)"]
    for n, line in enumerate(lines):
        draw.text(((left + 24) * px, (y + 0.5 + n * 4.4) * px), line, fill=0, font=small)
    bar_mm = 100.0 if cell_w >= 115 else 50.0
    bar_top = y + 16
    draw.rectangle([round(left * px), round(bar_top * px), round((left + bar_mm) * px) - 1,
                    round((bar_top + 1.2) * px)], fill=0)
    for tick in range(0, int(bar_mm) + 1, 10):
        x = round((left + tick) * px) - (1 if tick == bar_mm else 0)
        tick_line = [(x, round(bar_top * px)), (x, round((bar_top + 3) * px))]
        draw.line(tick_line, fill=0, width=max(1, round(0.3 * px)))
    draw.text(((left + bar_mm + 2) * px, (bar_top - 0.8) * px), f"{bar_mm:.0f} mm", fill=0, font=small)


def write_pdf(pages: Sequence[Image.Image], path: str | Path, dpi: int = 300) -> None:
    """The pages as one PDF, each page the size of A4 at `dpi` (true size when printed at 100 %)."""
    first, *rest = pages
    first.save(path, format="PDF", resolution=float(dpi), save_all=True, append_images=rest)
