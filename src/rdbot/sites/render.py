"""A site drawn for its builder: walls, rooms, markers with their ids, and optionally a planned path."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from rdbot.nav.grid import reduce_any
from rdbot.sites.floorplan import Box, SpaceKind, load_geometry
from rdbot.sites.model import Marker, Site

PIXELS_PER_METER = 30.0

_FLOOR = (252, 252, 250)
_WALL = (45, 45, 50)
_ROOM_TINT = (214, 230, 248)
_KITCHEN_TINT = (214, 242, 214)
_ROOM_TEXT = (40, 70, 120)
_OTHER_TEXT = (120, 120, 120)
_KITCHEN_MARK = (20, 140, 40)
_ROOM_MARK = (30, 90, 200)
_WAYPOINT_MARK = (230, 120, 0)
_PATH = (220, 30, 30)
_BEHIND_M = 0.5  # a point this far behind a marker is inside the room it names


def render_site(
    site: Site, pixels_per_meter: float = PIXELS_PER_METER, path: Sequence[tuple[float, float]] = ()
) -> Image.Image:
    """An RGB picture of `site` at about `pixels_per_meter`; `path` is a polyline of (x, y) metres.

    The map is shrunk by a whole number of pixels, a block with any wall pixel staying a wall,
    so thin walls never vanish. A strip above the plan holds the site's name and a 5 m bar.
    """
    if not (math.isfinite(pixels_per_meter) and pixels_per_meter > 0):
        raise ValueError(f"pixels_per_meter must be a positive number, got {pixels_per_meter!r}")
    factor = max(1, round(1 / (pixels_per_meter * site.meters_per_pixel)))
    scale = 1 / (factor * site.meters_per_pixel)
    walls = reduce_any(site.walls(), factor, outside=False)
    rooms = _rooms(site)
    pixels = np.empty((*walls.shape, 3), dtype=np.uint8)
    pixels[:] = _FLOOR
    for room in rooms:
        if room.box is not None and room.tint is not None:
            rows = slice(round(room.box.y0 * scale), round(room.box.y1 * scale))
            pixels[rows, round(room.box.x0 * scale) : round(room.box.x1 * scale)] = room.tint
    pixels[walls] = _WALL
    plan = Image.fromarray(pixels)
    draw = ImageDraw.Draw(plan)
    size = max(9, round(0.45 * scale))
    font = ImageFont.load_default(size=size)
    small = ImageFont.load_default(size=max(8, round(size * 0.8)))
    if len(path) >= 2:  # under the labels, which stay readable where it passes
        points = [(x * scale, y * scale) for x, y in path]
        draw.line(points, fill=_PATH, width=max(2, round(0.12 * scale)))
        for x, y in (points[0], points[-1]):  # rings, so the marker and its id show through
            r = max(4, round(0.3 * scale))
            draw.ellipse((x - r, y - r, x + r, y + r), outline=_PATH, width=max(2, round(0.08 * scale)))
    for room in rooms:
        at = (room.x * scale, room.y * scale)
        draw.text(at, room.name, fill=room.text, font=room.font(font, small), anchor="mm")
    room_doors = {m for room in site.rooms.values() for m in room.marker_ids}
    for marker in site.markers.values():
        if marker.id in site.home_markers:
            colour = _KITCHEN_MARK
        else:
            colour = _ROOM_MARK if marker.id in room_doors else _WAYPOINT_MARK
        _draw_marker(draw, marker, colour, scale, small)
    header = max(24, round(1.4 * scale))
    image = Image.new("RGB", (plan.width, plan.height + header), _FLOOR)
    image.paste(plan, (0, header))
    _draw_header(ImageDraw.Draw(image), site, scale, header, font)
    return image


@dataclass(frozen=True, slots=True)
class _RoomLabel:
    """A room's name where it is drawn, and its box and tint when the plan's geometry is known."""

    name: str
    x: float
    y: float
    ordered: bool  # a room staff can order to, or the kitchen
    box: Box | None = None
    tint: tuple[int, int, int] | None = None

    @property
    def text(self) -> tuple[int, int, int]:
        return _ROOM_TEXT if self.ordered else _OTHER_TEXT

    def font(self, large: ImageFont.ImageFont, small: ImageFont.ImageFont) -> ImageFont.ImageFont:
        return large if self.ordered else small


def planned_path(site: Site, origin: str, destination: str) -> list[tuple[float, float]]:
    """The smoothed planned path between the calibrated poses of two places (room names in any case,
    'kitchen' or marker ids), as (x, y) metres: UnknownPlace for a place the site lacks, NoPath (a
    ValueError) when no path joins them."""
    from rdbot.nav import astar, waypoints  # the planner (and numba) only when a path is asked for
    from rdbot.sites.spelling import room_spelling

    start = site.place(room_spelling(site.rooms, origin)).pose
    goal = site.place(room_spelling(site.rooms, destination)).pose
    grid = site.grid()
    cells = astar(grid.blocked, grid.cell_of(start.x, start.y), grid.cell_of(goal.x, goal.y))
    corners = waypoints(cells, grid.blocked, smooth=True)
    inner = [grid.center_of(row, col) for row, col in corners[1:-1]]
    return [(start.x, start.y), *inner, (goal.x, goal.y)]


def _behind(marker: Marker, distance: float) -> tuple[float, float]:
    return marker.x - distance * math.cos(marker.facing), marker.y - distance * math.sin(marker.facing)


def _rooms(site: Site) -> list[_RoomLabel]:
    """Every room of the plan if the site has a geometry (tinted when ordered to), else one per marker."""
    named = {room.name: site.markers[room.marker_id] for room in site.rooms.values()}
    kitchen = site.markers[site.kitchen_marker]
    if site.geometry_path is None:  # only the markers are known: name each room just behind its marker
        labels = []
        for name, marker in [*named.items(), ("Kitchen", kitchen)]:
            x, y = _behind(marker, 1.2)
            x, y = min(max(x, 1.0), site.width_m - 1.0), min(max(y, 0.5), site.height_m - 0.5)
            labels.append(_RoomLabel(name, x, y, ordered=True))
        return labels
    labels = []
    for space in load_geometry(site.geometry_path)[1].spaces:
        if space.kind is not SpaceKind.ROOM:
            continue
        inside = [m for m in (*named.values(), kitchen) if _contains(space.box, _behind(m, _BEHIND_M))]
        tint = _KITCHEN_TINT if kitchen in inside else _ROOM_TINT if inside else None
        labels.append(_RoomLabel(space.name, *space.box.center, bool(inside), space.box, tint))
    return labels


def _contains(box: Box, point: tuple[float, float]) -> bool:
    x, y = point
    return box.x0 <= x <= box.x1 and box.y0 <= y <= box.y1


def _draw_marker(
    draw: ImageDraw.ImageDraw, marker: Marker, colour: tuple[int, int, int], scale: float,
    font: ImageFont.ImageFont,
) -> None:
    """A dot on the wall, a tick toward where the marker faces, and its id in front of it."""
    x, y = marker.x * scale, marker.y * scale
    r = max(3, round(0.16 * scale))
    tip = (x + 0.45 * scale * math.cos(marker.facing), y + 0.45 * scale * math.sin(marker.facing))
    draw.line([(x, y), tip], fill=colour, width=max(1, r // 2))
    draw.ellipse((x - r, y - r, x + r, y + r), fill=colour, outline=(255, 255, 255))
    label_at = (x + 0.75 * scale * math.cos(marker.facing), y + 0.75 * scale * math.sin(marker.facing))
    draw.text(label_at, str(marker.id), fill=colour, font=font, anchor="mm")


def _draw_header(
    draw: ImageDraw.ImageDraw, site: Site, scale: float, height: int, font: ImageFont.ImageFont
) -> None:
    """The site's name and a 5 m scale bar, in the strip above the plan."""
    middle = height / 2
    draw.text((0.3 * scale, middle), f"{site.name}", fill=_WALL, font=font, anchor="lm")
    x1 = draw.im.size[0] - 0.3 * scale
    x0 = x1 - 5 * scale
    bar = max(2, 0.1 * scale)
    draw.rectangle((x0, middle - bar / 2, x1, middle + bar / 2), fill=_WALL)
    draw.text((x0 - 0.2 * scale, middle), "5 m", fill=_WALL, font=font, anchor="rm")
