"""A larger floor made of copies of a site: the same rooms, markers and corridors per square metre.

    site_toml = tile_site(SHIPPED / "floor-f", folder, columns=2, rows=2)   # 4x floor-f's area
    site = load_site(site_toml)

The site's plan (its geometry.toml) is laid out `columns` x `rows` times, side by side, every
other wing mirrored (left-right in odd columns, top-bottom in odd rows), so that the corridors
that reach a wing's facade meet their mirror image across it: each such pair of corridors gets a
door through the facade in the middle of the stretch they share (at most MAX_WALL_M of wall
between them, as any door), and the wings make one floor. The first wing keeps the site's names
and marker ids (its kitchen is the floor's kitchen); the robot's grid cells grow if it must, to
hold the floor in MAX_GRID_CELLS (floor-f x 4: 0.32 m, not 0.20); wing k > 0 gets " #k" after each space's
name, its rooms another letter in place of the first ("F-032" -> "G-032"), and its markers
fresh ids no marker of the site uses (nor the home alias). Deterministic: the same site gives
the same files. The result is written as geometry.toml and site.toml into `target`.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rdbot.nav.grid import CELL_SIZE_M, MAX_GRID_CELLS
from rdbot.sites.floorplan import MAX_WALL_M

_FLIP = {"east": "west", "west": "east", "north": "south", "south": "north"}
_MAX_ID = 249  # DICT_4X4_250


class _Wing:
    """Where copy k of the plan lies: its offset (m) and which ways it is mirrored."""

    def __init__(self, k: int, column: int, row: int, width: float, height: float) -> None:
        self.k, self.width, self.height = k, width, height
        self.dx, self.dy = column * width, row * height
        self.flip_x, self.flip_y = column % 2 == 1, row % 2 == 1

    def x(self, x: float) -> float:
        return round(self.dx + (self.width - x if self.flip_x else x), 4)

    def y(self, y: float) -> float:
        return round(self.dy + (self.height - y if self.flip_y else y), 4)

    def box(self, box: list[float]) -> list[float]:
        xs, ys = sorted((self.x(box[0]), self.x(box[2]))), sorted((self.y(box[1]), self.y(box[3])))
        return [xs[0], ys[0], xs[1], ys[1]]

    def name(self, name: str) -> str:
        return name if self.k == 0 else f"{name} #{self.k}"

    def facing(self, facing: str | float) -> str | float:
        if isinstance(facing, str):
            flip = self.flip_x if facing in ("east", "west") else self.flip_y
            return _FLIP[facing] if flip else facing
        degrees = 180.0 - facing if self.flip_x else facing
        return -degrees if self.flip_y else degrees


def _wall(a: list[float], b: list[float]) -> int | None:
    """0 if boxes a and b stand side by side in x across at most MAX_WALL_M of wall (it runs
    north-south), 1 if one stands above the other so, None if they share no wall."""
    for axis in (0, 1):
        gap = max(b[axis] - a[axis + 2], a[axis] - b[axis + 2])
        if 0 < gap <= MAX_WALL_M and min(a[3 - axis], b[3 - axis]) > max(a[1 - axis], b[1 - axis]):
            return axis
    return None


def _door_at(a: list[float], b: list[float], width: float) -> float | None:
    """The middle of the stretch of wall boxes a and b share, if a door `width` wide fits in it."""
    axis = _wall(a, b)
    if axis is None:
        return None
    low, high = max(a[1 - axis], b[1 - axis]), min(a[3 - axis], b[3 - axis])
    return round((low + high) / 2, 4) if high - low >= width + 0.2 else None


def _geometry(plan: Mapping[str, Any], wings: list[_Wing], columns: int, rows: int) -> dict[str, Any]:
    out: dict[str, Any] = {"name": f"{plan['name']}-x{columns * rows}", "width_m": plan["width_m"] * columns,
                           "height_m": plan["height_m"] * rows, "door_width_m": plan.get("door_width_m", 1.2),
                           "corridor": [], "room": [], "door": []}
    for wing in wings:
        for kind in ("corridor", "room"):
            out[kind] += [{"name": wing.name(space["name"]), "box": wing.box(space["box"])}
                          for space in plan.get(kind, [])]
        boxes = {s["name"]: s["box"] for kind in ("corridor", "room") for s in plan.get(kind, [])}
        for door in plan.get("door", []):
            a, b = door["between"]
            along_y = _wall(boxes[a], boxes[b]) == 0  # a north-south wall: `at` is a y
            at = wing.y(door["at"]) if along_y else wing.x(door["at"])
            out["door"].append({**door, "between": [wing.name(a), wing.name(b)], "at": at})
    corridors = [(w, c) for w in wings for c in plan.get("corridor", [])]
    for i, (wa, a) in enumerate(corridors):
        for wb, b in corridors[i + 1:]:
            if wa is wb:
                continue
            at = _door_at(wa.box(a["box"]), wb.box(b["box"]), out["door_width_m"])
            if at is not None:
                out["door"].append({"between": [wa.name(a["name"]), wb.name(b["name"])], "at": at})
    return out


def _site(doc: Mapping[str, Any], wings: list[_Wing], geometry_name: str) -> dict[str, Any]:
    ids = sorted(m["id"] for m in doc.get("marker", []))
    free = iter(n for n in range(_MAX_ID + 1) if n not in ids and n != doc.get("home_alias", 0))
    out = {key: value for key, value in doc.items() if key not in ("marker", "room")}
    out.update(name=f"{doc['name']}-x{len(wings)}", geometry=geometry_name, marker=[], room=[])
    area = len(wings) * wings[0].width * wings[0].height  # the robot's grid must hold it (nav.grid)
    cell = max(doc.get("cell_size_m", CELL_SIZE_M), math.ceil(105 * math.sqrt(area / MAX_GRID_CELLS)) / 100)
    out["cell_size_m"] = cell
    for wing in wings:
        fresh = {n: (n if wing.k == 0 else next(free)) for n in ids}
        for marker in doc.get("marker", []):
            label = marker["label"] if wing.k == 0 else f"{marker['label']} (wing {wing.k + 1})"
            out["marker"].append({**marker, "id": fresh[marker["id"]], "x": wing.x(marker["x"]),
                                  "y": wing.y(marker["y"]), "facing": wing.facing(marker["facing"]),
                                  "label": label})
        for room in doc.get("room", []):
            name = room["name"] if wing.k == 0 else chr(ord(room["name"][0]) + wing.k) + room["name"][1:]
            moved = {**room, "name": name, "marker": fresh[room["marker"]]}
            if "second_doors" in room:
                moved["second_doors"] = [fresh[n] for n in room["second_doors"]]
            out["room"].append(moved)
    return out


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    return json.dumps(value) if isinstance(value, str) else repr(value)


def to_toml(doc: Mapping[str, Any], prefix: str = "") -> str:
    """`doc` as TOML: plain keys, then arrays of tables, then tables (values: str, bool, number, list)."""
    plain = [f"{key} = {_value(v)}" for key, v in doc.items() if not isinstance(v, dict)
             and not (isinstance(v, list) and v and isinstance(v[0], dict))]
    lines = plain + [""]
    for key, v in doc.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            for table in v:
                lines += [f"[[{prefix}{key}]]", to_toml(table, f"{prefix}{key}.").rstrip(), ""]
        elif isinstance(v, dict):
            lines += [f"[{prefix}{key}]", to_toml(v, f"{prefix}{key}.").rstrip(), ""]
    return "\n".join(lines)


def tile_site(source: Path, target: Path, columns: int = 2, rows: int = 2) -> Path:
    """Write a floor of `columns` x `rows` wings of the site in folder `source` into `target`; its
    site.toml."""
    if not (isinstance(columns, int) and isinstance(rows, int) and columns >= 1 and rows >= 1):
        raise ValueError(f"tile_site: columns and rows must be whole numbers, 1 or more, got {columns}, "
                         f"{rows}")
    doc = tomllib.loads((source / "site.toml").read_text())
    if "geometry" not in doc:
        raise ValueError(f"{source.name}/site.toml has no geometry (a plan in metres): only a site with "
                         "one can be tiled")
    plan = tomllib.loads((source / doc["geometry"]).read_text())
    if len(doc.get("marker", [])) * columns * rows > _MAX_ID:
        raise ValueError(f"{columns * rows} wings of {len(doc['marker'])} markers need more ids than "
                         f"DICT_4X4_250 holds ({_MAX_ID + 1}): ask for fewer wings")
    wings = [_Wing(row * columns + column, column, row, plan["width_m"], plan["height_m"])
             for row in range(rows) for column in range(columns)]
    target.mkdir(parents=True, exist_ok=True)
    header = f"# Generated by rdbot.sites.tiling from {source.name}: {columns} x {rows} wings. Do not edit.\n"
    (target / "geometry.toml").write_text(header + to_toml(_geometry(plan, wings, columns, rows)))
    (target / "site.toml").write_text(header + to_toml(_site(doc, wings, "geometry.toml")))
    return target / "site.toml"

