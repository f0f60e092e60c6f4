"""Reading and validating a site file (TOML) into a `Site`, with one message per problem found."""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rdbot.geometry import Pose, wrap_angle
from rdbot.nav.grid import CELL_SIZE_M, ROBOT_RADIUS_M, CoarseGrid
from rdbot.nav.mapbin import MapFormatError, read_map
from rdbot.sites.fields import Problems, SiteError, read_toml
from rdbot.sites.floorplan import cache_dir, generated_map
from rdbot.sites.model import Marker, Room, Site, calibrated_pose

SHIPPED = Path(__file__).resolve().parent
"""The folder of the sites shipped with the package, one sub-folder holding a site.toml each."""

DEMO_SITE = "floor-f"
READING_DISTANCE_M = 0.90
MAX_MARKER_ID = 249  # the largest ArUco id of DICT_4X4_250, the dictionary the robot's markers are from
MARKER_SIDE_M = 0.15
"""The printed black square's side when the site file does not say (floor-f's markers)."""
"""ArUco DICT_4X4_250 holds ids 0..249."""

COMPASS = {"east": 0.0, "south": 90.0, "west": 180.0, "north": -90.0}
"""Plan directions in degrees from +x toward +y: north is the top of the plan (toward y = 0)."""

_FACE_PROBE_M = 0.05
_SETTINGS = ("base", "brain", "mission", "sim")
_TOP_KEYS = (
    "name", "map", "geometry", "meters_per_pixel", "cell_size_m", "robot_radius_m", "reading_distance_m",
    "marker_side_m",
    "kitchen_marker", "home_alias", "marker", "room", *_SETTINGS,
)
_PIN = re.compile(r"\d{4,8}")


def load_site(path: str | Path) -> Site:
    """The site described by the TOML file at `path`; SiteError listing every problem found."""
    path = Path(path).resolve()
    source = f"{path.parent.name}/{path.name}" if path.name == "site.toml" else path.name
    problems = Problems(source)
    read = read_toml(path, problems)
    problems.raise_if_any()
    assert read is not None
    doc = read[1]
    problems.only(doc, _TOP_KEYS)
    name = problems.text(doc, "name", default=path.parent.name if path.name == "site.toml" else path.stem)
    scale = problems.number(doc, "meters_per_pixel", positive=True)
    cell = problems.number(doc, "cell_size_m", default=CELL_SIZE_M, positive=True)
    radius = problems.number(doc, "robot_radius_m", default=ROBOT_RADIUS_M, positive=True)
    reading = problems.number(doc, "reading_distance_m", default=READING_DISTANCE_M, positive=True)
    side = problems.number(doc, "marker_side_m", default=MARKER_SIDE_M, positive=True)
    if side is not None and not 0.02 <= side <= 1.0:
        problems.add("marker_side_m", f"expected the printed black square's side in metres, 0.02 to 1.0, "
                     f"got {side!r} (measure a printed marker's black square)")
    kitchen = problems.integer(doc, "kitchen_marker", low=0, high=MAX_MARKER_ID)
    alias = problems.integer(doc, "home_alias", default=0, low=0, high=MAX_MARKER_ID)
    settings = {key: _settings(problems, doc, key) for key in _SETTINGS}
    markers = _markers(problems, doc, reading or READING_DISTANCE_M)
    rooms = _rooms(problems, doc, markers, kitchen)
    if kitchen is not None and kitchen not in markers:
        problems.add("kitchen_marker", f"no marker has id {kitchen}; add it as a [[marker]]")
    map_path, geometry_path = _map_source(problems, doc, path.parent, scale)
    walls = _walls(problems, map_path, geometry_path, scale)
    grid = None
    if walls is not None and scale is not None and cell is not None and radius is not None:
        try:
            grid = CoarseGrid.from_walls(walls, scale, cell, radius)
        except ValueError as exc:
            problems.add("cell_size_m", str(exc))
    if walls is not None and grid is not None:
        for where, marker in markers.values():
            _check_placement(problems, where, marker, walls, grid)
    problems.raise_if_any()
    assert name and map_path and scale and cell and radius and reading and side and kitchen is not None
    assert alias is not None and walls is not None and grid is not None
    site = Site(
        name=name,
        source=path,
        map_path=map_path,
        meters_per_pixel=scale,
        cell_size_m=cell,
        robot_radius_m=radius,
        reading_distance_m=reading,
        marker_side_m=side,
        markers={marker_id: marker for marker_id, (_, marker) in markers.items()},
        rooms=rooms,
        kitchen_marker=kitchen,
        home_markers=frozenset({kitchen, alias}),
        wall_raster=walls,
        coarse_grid=grid,
        base_settings=settings["base"],
        brain_settings=settings["brain"],
        mission_settings=settings["mission"],
        sim_settings=settings["sim"],
        geometry_path=geometry_path,
    )
    return site


def shipped_sites() -> list[str]:
    """Names of the sites shipped with the package ("floor-f", ...)."""
    return sorted(folder.name for folder in SHIPPED.iterdir() if (folder / "site.toml").is_file())


@functools.cache
def demo_site() -> Site:
    """The demonstration site floor-f (loaded once per process; its map is generated when first needed)."""
    return load_site(SHIPPED / DEMO_SITE / "site.toml")


def resolve_site(name_or_path: str | Path) -> Site:
    """A `--site` value: a shipped site's name ("floor-f"), a site file, or a folder with a site.toml."""
    text = str(name_or_path)
    if text == DEMO_SITE:
        return demo_site()
    if text in shipped_sites():
        return load_site(SHIPPED / text / "site.toml")
    path = Path(name_or_path)
    if path.is_dir():
        path = path / "site.toml"
    if not path.is_file():
        raise SiteError([
            f"{text}: no such site file, and no shipped site of that name: give the path of a site "
            f"file (TOML) or one of: {', '.join(shipped_sites())}"
        ])
    return load_site(path)


def _settings(problems: Problems, doc: Mapping[str, Any], key: str) -> dict[str, Any]:
    table = doc.get(key, {})
    if not isinstance(table, dict):
        problems.add(key, f"expected a table ([{key}]) of that part's settings, got {table!r}")
        return {}
    return table


def _facing(problems: Problems, table: Mapping[str, Any], where: str) -> float | None:
    value = table.get("facing")
    if isinstance(value, str) and value.lower() in COMPASS:
        return math.radians(COMPASS[value.lower()])
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return wrap_angle(math.radians(value))
    problems.add(
        f"{where}: facing",
        f"expected the direction the marker's face points into the corridor: one of "
        f"{', '.join(map(repr, COMPASS))} (north = top of the plan) or degrees from +x toward +y, "
        f"got {value!r}" if "facing" in table else "missing: give the direction its face points, e.g. 'west'",
    )
    return None


def _markers(
    problems: Problems, doc: Mapping[str, Any], reading: float
) -> dict[int, tuple[str, Marker]]:
    """Marker id -> (where it is in the file, the marker); duplicates and bad entries are reported."""
    markers: dict[int, tuple[str, Marker]] = {}
    for i, table in enumerate(problems.tables(doc, "marker")):
        marker_id = problems.integer(table, "id", f"marker[{i}]", low=0, high=MAX_MARKER_ID)
        where = f"marker[{i}] (id {marker_id})" if marker_id is not None else f"marker[{i}]"
        problems.only(table, ("id", "x", "y", "facing", "label", "pose"), where)
        x, y = problems.number(table, "x", where), problems.number(table, "y", where)
        facing = _facing(problems, table, where)
        label = problems.text(table, "label", where, default=f"Marker {marker_id}")
        pose = problems.numbers(table, "pose", where, 3, default=None)
        if marker_id is None or x is None or y is None or facing is None or label is None:
            continue
        if marker_id in markers:
            first = markers[marker_id][0]
            problems.add(where, f"duplicate id: {first} has it too; every marker needs its own")
            continue
        standing = (
            Pose(pose[0], pose[1], wrap_angle(math.radians(pose[2])))
            if pose is not None
            else calibrated_pose(x, y, facing, reading)
        )
        markers[marker_id] = (where, Marker(marker_id, x, y, facing, label, standing))
    return markers


def default_pin(room_name: str) -> str | None:
    """The patient PIN rule: the last 4 digits of the room name, zero-padded ("F-024" -> "0024")."""
    digits = re.sub(r"\D", "", room_name)
    return digits[-4:].zfill(4) if digits else None


def _rooms(
    problems: Problems, doc: Mapping[str, Any], markers: Mapping[int, tuple[str, Marker]], kitchen: int | None
) -> dict[str, Room]:
    rooms: dict[str, Room] = {}
    owners: dict[int, str] = {}  # marker id -> the room it confirms: one room per marker
    for i, table in enumerate(problems.tables(doc, "room")):
        name = problems.text(table, "name", f"room[{i}]")
        where = f"room[{i}] ({name})" if name else f"room[{i}]"
        problems.only(table, ("name", "marker", "pin", "second_doors"), where)
        marker_id = problems.integer(table, "marker", where, low=0, high=MAX_MARKER_ID)
        others = table.get("second_doors", [])
        if not isinstance(others, list) or any(isinstance(m, bool) or not isinstance(m, int) for m in others):
            problems.add(f"{where}: second_doors", f"expected a list of marker ids, got {others!r}")
            others = []
        pin = table.get("pin", default_pin(name) if name else None)
        if name is None or marker_id is None:
            continue
        if name in rooms:
            problems.add(where, "duplicate room name; every room needs its own")
            continue
        for key, ids in (("marker", [marker_id]), ("second_doors", others)):
            for unknown in (m for m in ids if m not in markers):
                problems.add(f"{where}: {key}", f"no marker has id {unknown}; add it as a [[marker]] first")
            for shared in (m for m in ids if m in owners):
                problems.add(f"{where}: {key}", f"marker {shared} is already a door of room {owners[shared]}")
        owners.update(dict.fromkeys([marker_id, *others], name))
        if marker_id == kitchen:
            problems.add(f"{where}: marker", f"{marker_id} is the kitchen marker; a room needs its own")
        if pin is None:
            problems.add(f"{where}: pin", "the name has no digits to make the PIN from: give pin = \"1234\"")
        elif not (isinstance(pin, str) and _PIN.fullmatch(pin)):
            problems.add(f"{where}: pin", f"expected a string of 4 to 8 digits, got {pin!r}")
        else:
            rooms[name] = Room(name, marker_id, pin, tuple(others))
    return rooms


def _map_source(
    problems: Problems, doc: Mapping[str, Any], folder: Path, scale: float | None
) -> tuple[Path | None, Path | None]:
    """(map.bin path, geometry path or None); for a geometry, the map is generated into the cache."""
    if ("map" in doc) == ("geometry" in doc):
        problems.add(
            "map", "give either map = 'map.bin' (a raster) or geometry = 'geometry.toml' (a plan in metres)"
        )
        return None, None
    key = "map" if "map" in doc else "geometry"
    relative = problems.text(doc, key)
    if relative is None:
        return None, None
    path = (folder / relative).resolve()
    if key == "map":
        return path, None
    if scale is None:
        return None, path
    try:
        return generated_map(path, scale), path
    except FileNotFoundError:
        problems.add("geometry", f"file not found: {path}")
    except SiteError as exc:
        problems.messages.extend(exc.problems)
    except OSError as exc:
        problems.add(
            "geometry", f"cannot write the generated map into {cache_dir()}: {exc}; "
            "set XDG_CACHE_HOME to a writable folder"
        )
    return None, path


def _walls(
    problems: Problems, map_path: Path | None, geometry_path: Path | None, scale: float | None
) -> np.ndarray | None:
    if map_path is None:
        return None
    key = "map" if geometry_path is None else "geometry"
    try:
        return read_map(map_path)
    except FileNotFoundError:
        problems.add(key, f"file not found: {map_path}")
    except MapFormatError as exc:
        problems.add(key, str(exc))
    except OSError as exc:
        problems.add(key, f"cannot read {map_path}: {exc.strerror}")
    return None


def _check_placement(
    problems: Problems, where: str, marker: Marker, walls: np.ndarray, grid: CoarseGrid
) -> None:
    """A marker must hang on the map with floor in front of its face, and its robot pose must be free."""
    scale = grid.meters_per_pixel
    height, width = walls.shape
    if not (0 <= marker.x < width * scale and 0 <= marker.y < height * scale):
        problems.add(
            where, f"at ({marker.x:.2f}, {marker.y:.2f}), outside the map "
            f"(x 0 to {width * scale:.2f} m, y 0 to {height * scale:.2f} m)"
        )
        return
    front_x = marker.x + _FACE_PROBE_M * math.cos(marker.facing)
    front_y = marker.y + _FACE_PROBE_M * math.sin(marker.facing)
    col, row = math.floor(front_x / scale), math.floor(front_y / scale)
    if not (0 <= row < height and 0 <= col < width) or walls[row, col]:
        problems.add(
            where, f"inside a wall at ({marker.x:.2f}, {marker.y:.2f}): no floor in front of its face "
            f"(facing {math.degrees(marker.facing):.0f} degrees); put x, y on a wall's face and point "
            "`facing` into the corridor"
        )
        return
    pose = marker.pose
    try:
        cell = grid.cell_of(pose.x, pose.y)
    except ValueError:
        problems.add(where, f"its calibrated pose ({pose.x:.2f}, {pose.y:.2f}) is off the map")
        return
    if grid.blocked[cell]:
        problems.add(
            where, f"its calibrated pose ({pose.x:.2f}, {pose.y:.2f}) is within the robot's radius "
            f"({grid.robot_radius_m} m) of a wall, so the robot cannot stand there: move the marker, "
            "or give pose = [x, y, heading_degrees]"
        )
