"""The ground-truth floor: the fine wall raster, extra obstacles not on the map, and its distance field.

    floor = Floor(walls, meters_per_pixel=0.007378, obstacles=[Box(4.0, 10.0, 1.0, 0.6)])
    floor.clearance(x, y)            # metres to the nearest wall or obstacle
    floor.cast(x, y, angle, 2.0)     # where a ray from (x, y) first meets something, or 2.0

`walls` is a bool raster, rows = y downwards, columns = x (SPEC §3). The distance field is computed
once per raster (cached, shared by every Floor over the same walls) at `field_cell_m` resolution,
blocking a cell if any wall pixel falls in it; distances to walls are then good to about a third of
a cell (under 1 cm at the default 2 cm).
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from rdbot.sim.kernels import geometry
from rdbot.sim.kernels.edt import distance_transform
from rdbot.sim.scenery.obstacles import Box, Disc, Obstacle, positive_metres, shape_arrays

DEFAULT_FIELD_CELL_M = 0.02
_CACHE_SIZE = 4
_NO_SHAPES = np.zeros((0, 3))


@dataclass(frozen=True, slots=True)
class WallField:
    """Distances (m) from each cell centre to the nearest wall cell, with a blocked one-cell border."""

    distances: np.ndarray
    cell_m: float


_field_cache: dict[tuple[bytes, float, int], WallField] = {}


def wall_field(walls: np.ndarray, meters_per_pixel: float, cell_m: float = DEFAULT_FIELD_CELL_M) -> WallField:
    """The distance field of a wall raster at about `cell_m` (a whole number of pixels), cached per raster."""
    pixels = max(1, round(cell_m / meters_per_pixel))
    digest = hashlib.blake2b(walls.tobytes(), digest_size=16)
    digest.update(repr(walls.shape).encode())
    key = (digest.digest(), meters_per_pixel, pixels)
    if key in _field_cache:
        _field_cache[key] = _field_cache.pop(key)  # most recently used last
    else:
        if len(_field_cache) >= _CACHE_SIZE:
            del _field_cache[next(iter(_field_cache))]
        rows, cols = -(-walls.shape[0] // pixels), -(-walls.shape[1] // pixels)
        padded = np.zeros((rows * pixels, cols * pixels), dtype=np.bool_)
        padded[: walls.shape[0], : walls.shape[1]] = walls
        blocked = padded.reshape(rows, pixels, cols, pixels).any(axis=(1, 3))
        blocked = np.pad(blocked, 1, constant_values=True)
        cell = pixels * meters_per_pixel
        _field_cache[key] = WallField(distance_transform(blocked) * cell, cell)
    return _field_cache[key]


@dataclass(frozen=True, slots=True)
class Nearest:
    """The nearest thing to a point: its distance (m, negative when inside), kind and index."""

    distance: float
    kind: int
    index: int


class Floor:
    """Walls, extra obstacles and their distance field; every query is in metres in the map frame.

    `scene` (field, cell, discs, boxes) and `raster` (walls, metres per pixel) are the tuples the
    compiled kernels take (`kernels.layout`); `Nearest.kind` is one of `layout.WALL`, `OBSTACLE`,
    `PERSON`.
    """

    def __init__(
        self,
        walls: np.ndarray,
        meters_per_pixel: float,
        obstacles: Iterable[Obstacle] = (),
        *,
        field_cell_m: float = DEFAULT_FIELD_CELL_M,
    ) -> None:
        walls = np.asarray(walls)
        if walls.ndim != 2 or walls.size == 0:
            raise ValueError(f"walls must be a non-empty 2-D raster (rows = y, cols = x), got {walls.shape}")
        if walls.dtype != np.bool_:
            raise ValueError(f"walls must be a bool raster (True = wall), got dtype {walls.dtype}")
        self.walls = np.ascontiguousarray(walls)
        self.meters_per_pixel = positive_metres("meters_per_pixel", meters_per_pixel)
        self.obstacles = tuple(obstacles)
        for obstacle in self.obstacles:
            if not isinstance(obstacle, Disc | Box):
                raise ValueError(f"an obstacle must be a Disc or a Box, got {obstacle!r}")
        self.field = wall_field(walls, self.meters_per_pixel, positive_metres("field_cell_m", field_cell_m))
        self.width_m = walls.shape[1] * self.meters_per_pixel
        self.height_m = walls.shape[0] * self.meters_per_pixel
        self.discs, self.boxes = shape_arrays(self.obstacles)
        self.scene = (self.field.distances, self.field.cell_m, self.discs, self.boxes)
        self.raster = (self.walls, self.meters_per_pixel)

    def nearest(self, x: float, y: float, people: np.ndarray = _NO_SHAPES) -> Nearest:
        """The nearest wall, obstacle or person (rows of `people`: x, y, radius) to the point."""
        d, kind, index = geometry.nearest(self.scene, people, x, y)
        return Nearest(d, kind, index)

    def clearance(self, x: float, y: float, people: np.ndarray = _NO_SHAPES) -> float:
        """Metres from the point to the nearest wall, obstacle or person (negative inside one)."""
        return self.nearest(x, y, people).distance

    def wall_distance(self, x: float, y: float) -> float:
        """Metres from the point to the nearest wall of the map (negative inside a wall)."""
        return geometry.wall_sdf(self.field.distances, self.field.cell_m, x, y)

    def cast(
        self, x: float, y: float, angle: float, max_range: float, people: np.ndarray = _NO_SHAPES
    ) -> float:
        """How far the ray from (x, y) at `angle` goes before a wall, obstacle or person (<= max_range)."""
        return geometry.trace(self.scene, self.raster, people, x, y, angle, max_range)

    def cast_many(
        self, ox: np.ndarray, oy: np.ndarray, angles: np.ndarray, max_range: float,
        people: np.ndarray = _NO_SHAPES, out: np.ndarray | None = None,
    ) -> np.ndarray:
        """`cast` for arrays of rays at once (the fast path the sensors use)."""
        out = np.empty(len(angles)) if out is None else out
        geometry.cast_rays(self.scene, self.raster, people, ox, oy, angles, max_range, out)
        return out
