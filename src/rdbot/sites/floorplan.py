"""A floor described in metres (corridors, rooms, doors) and its deterministic rasterisation to map.bin.

Everything is wall until a space carves it out: each corridor and room is a free rectangle, the
strips left between them are the walls, and a door clears the strip between two spaces that face
each other across one wall. The map.bin is generated when first needed into a cache folder keyed
by a hash of the description, so no binary is ever committed or hand-edited.
"""

from __future__ import annotations

import enum
import hashlib
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rdbot.nav.mapbin import write_map
from rdbot.sites.fields import Problems, read_toml

GENERATOR_VERSION = 1
"""Bump when the rasterisation changes, so cached maps of the old rule are not reused."""

DOOR_WIDTH_M = 1.2
MAX_WALL_M = 1.0
"""A door crosses one wall; two spaces further apart than this don't share a wall."""


class SpaceKind(enum.Enum):
    """What a free rectangle is, for the reader and the renderer (both are floor to the robot)."""

    CORRIDOR = "corridor"
    ROOM = "room"


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned rectangle in metres, x0 < x1 and y0 < y1 (y downwards)."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def center(self) -> tuple[float, float]:
        """(x, y) of the middle."""
        return (self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2


@dataclass(frozen=True, slots=True)
class Space:
    """A named free rectangle: a corridor or a room."""

    name: str
    kind: SpaceKind
    box: Box


@dataclass(frozen=True, slots=True)
class Door:
    """An opening through the wall between two spaces; `opening` is the rectangle it clears."""

    between: tuple[str, str]
    opening: Box


@dataclass(frozen=True, slots=True)
class Geometry:
    """A whole floor: its extent in metres, the free spaces, and the doors between them."""

    width_m: float
    height_m: float
    spaces: tuple[Space, ...]
    doors: tuple[Door, ...]


def parse_geometry(document: Mapping[str, Any], source: str) -> Geometry:
    """The geometry described by a parsed TOML `document`; SiteError listing every problem."""
    problems = Problems(source)
    problems.only(document, ("name", "width_m", "height_m", "door_width_m", "corridor", "room", "door"))
    width = problems.number(document, "width_m", positive=True)
    height = problems.number(document, "height_m", positive=True)
    door_width = problems.number(document, "door_width_m", default=DOOR_WIDTH_M, positive=True)
    spaces: dict[str, Space] = {}
    for kind in SpaceKind:
        for i, table in enumerate(problems.tables(document, kind.value)):
            space = _space(problems, table, f"{kind.value}[{i}]", kind, width, height)
            if space is None:
                continue
            if space.name in spaces:
                problems.add(f"{kind.value}[{i}] ({space.name})", "duplicate name: each space needs its own")
                continue
            spaces[space.name] = space
    doors = []
    for i, table in enumerate(problems.tables(document, "door")):
        door = _door(problems, table, f"door[{i}]", spaces, door_width)
        if door is not None:
            doors.append(door)
    problems.raise_if_any()
    assert width is not None and height is not None
    return Geometry(width, height, tuple(spaces.values()), tuple(doors))


def _space(
    problems: Problems, table: Mapping[str, Any], where: str, kind: SpaceKind,
    width: float | None, height: float | None,
) -> Space | None:
    problems.only(table, ("name", "box"), where)
    name = problems.text(table, "name", where)
    where = f"{where} ({name})" if name else where
    corners = problems.numbers(table, "box", where, 4)
    if name is None or corners is None:
        return None
    x0, y0, x1, y1 = corners
    if not (x0 < x1 and y0 < y1):
        problems.add(f"{where}: box", f"expected [x0, y0, x1, y1], x0 < x1 and y0 < y1, got {list(corners)}")
        return None
    inside = width is None or height is None or (x0 >= 0 and y0 >= 0 and x1 <= width and y1 <= height)
    if not inside:
        problems.add(f"{where}: box", f"{list(corners)} runs outside the {width} m x {height} m floor")
        return None
    return Space(name, kind, Box(x0, y0, x1, y1))


def _door(
    problems: Problems, table: Mapping[str, Any], where: str, spaces: Mapping[str, Space],
    default_width: float | None,
) -> Door | None:
    problems.only(table, ("between", "at", "width"), where)
    between = table.get("between")
    at = problems.number(table, "at", where)
    width = problems.number(table, "width", where, default=default_width, positive=True)
    if not (isinstance(between, list) and len(between) == 2 and all(isinstance(n, str) for n in between)):
        problems.add(f"{where}: between", f"expected the names of two spaces, got {between!r}")
        return None
    unknown = [name for name in between if name not in spaces]
    if unknown:
        problems.add(f"{where}: between", f"no corridor or room named {', '.join(map(repr, unknown))}")
        return None
    if at is None or width is None:
        return None
    a, b = (spaces[name].box for name in between)
    opening = _opening(a, b, at, width)
    if isinstance(opening, str):
        problems.add(where, f"{between[0]!r} and {between[1]!r}: {opening}")
        return None
    return Door((between[0], between[1]), opening)


def _opening(a: Box, b: Box, at: float, width: float) -> Box | str:
    """The rectangle a door of `width` centred `at` clears between `a` and `b`, or why there is none."""
    half = width / 2
    if a.x1 <= b.x0 or b.x1 <= a.x0:
        west, east = (a, b) if a.x1 <= b.x0 else (b, a)
        low, high, gap, axis = max(a.y0, b.y0), min(a.y1, b.y1), east.x0 - west.x1, "y"
        opening = Box(west.x1, at - half, east.x0, at + half)
    elif a.y1 <= b.y0 or b.y1 <= a.y0:
        north, south = (a, b) if a.y1 <= b.y0 else (b, a)
        low, high, gap, axis = max(a.x0, b.x0), min(a.x1, b.x1), south.y0 - north.y1, "x"
        opening = Box(at - half, north.y1, at + half, south.y0)
    else:
        return "they overlap: a door joins two spaces on either side of one wall"
    if high <= low:
        return "they only meet at a corner: a door needs a wall they both face"
    if gap > MAX_WALL_M:
        return f"the wall between them is {gap:.2f} m thick (at most {MAX_WALL_M} m): they share no wall"
    if at - half < low or at + half > high:
        return (
            f"a {width} m door at {axis} = {at} runs past the wall they share "
            f"({axis} from {low} to {high}): move `at` or narrow `width`"
        )
    return opening


def load_geometry(path: Path) -> tuple[bytes, Geometry]:
    """The bytes of the TOML file at `path` and the geometry they describe; SiteError on any problem."""
    problems = Problems(path.name)
    read = read_toml(path, problems)
    problems.raise_if_any()
    assert read is not None
    data, document = read
    return data, parse_geometry(document, path.name)


def _pixels(start: float, end: float, meters_per_pixel: float) -> slice:
    return slice(round(start / meters_per_pixel), round(end / meters_per_pixel))


def rasterize(geometry: Geometry, meters_per_pixel: float) -> np.ndarray:
    """The wall raster (bool, True = wall, row 0 at the top) of `geometry` at `meters_per_pixel`."""
    shape = (round(geometry.height_m / meters_per_pixel), round(geometry.width_m / meters_per_pixel))
    walls = np.ones(shape, dtype=bool)
    for box in [space.box for space in geometry.spaces] + [door.opening for door in geometry.doors]:
        walls[_pixels(box.y0, box.y1, meters_per_pixel), _pixels(box.x0, box.x1, meters_per_pixel)] = False
    return walls


def cache_dir() -> Path:
    """Where generated maps are kept: $XDG_CACHE_HOME/rdbot, else ~/.cache/rdbot."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(base) if os.path.isabs(base) else Path.home() / ".cache") / "rdbot"


def generated_map(geometry_path: Path, meters_per_pixel: float) -> Path:
    """The map.bin of the geometry at `geometry_path`, generating it into `cache_dir()` if not there yet.

    The file name carries a hash of the description, the scale and GENERATOR_VERSION, so an
    edited description gets a fresh map and an unchanged one is generated once.
    """
    data, geometry = load_geometry(geometry_path)
    key = hashlib.sha256(data + f"|{meters_per_pixel!r}|v{GENERATOR_VERSION}".encode()).hexdigest()[:16]
    folder = cache_dir()
    target = folder / f"{geometry_path.parent.name}-{geometry_path.stem}-{key}.map.bin"
    if target.exists():
        return target
    walls = rasterize(geometry, meters_per_pixel)
    folder.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=folder, suffix=".part")
    os.close(handle)
    try:
        write_map(temporary, walls)
        os.replace(temporary, target)  # atomic: a concurrent reader sees the whole file or none
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)
    return target
