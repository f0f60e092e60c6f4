"""The coarse grid the planner works on (SPEC §3): 20 cm cells, any wall pixel blocks, walls inflated."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MAX_GRID_CELLS = 50_000
"""Most cells a coarse grid may hold (the first firmware's ~50 KB of RAM, one byte per cell)."""

CELL_SIZE_M = 0.20
ROBOT_RADIUS_M = 0.22


def reduce_any(fine: np.ndarray, factor: int, outside: bool = True) -> np.ndarray:
    """`fine` (2-D bool) in blocks of `factor` x `factor` pixels: a block is True if any pixel in it is.

    The last row and column of blocks may run past the raster's edge; that area counts as
    `outside` (True by default: beyond the plan's edge is no floor).
    """
    if factor < 1:
        raise ValueError(f"factor must be a whole number of pixels >= 1, got {factor}")
    height, width = fine.shape
    rows, cols = -(-height // factor), -(-width // factor)
    padded = np.full((rows * factor, cols * factor), outside, dtype=bool)
    padded[:height, :width] = fine
    return padded.reshape(rows, factor, cols, factor).any(axis=(1, 3))


def _disc_offsets(radius_cells: float) -> list[tuple[int, int]]:
    """Offsets of the cells whose square comes nearer than `radius_cells` to the centre of cell (0, 0)."""
    reach = math.ceil(radius_cells + 0.5)
    return [
        (dr, dc)
        for dr in range(-reach, reach + 1)
        for dc in range(-reach, reach + 1)
        if math.hypot(max(abs(dr) - 0.5, 0.0), max(abs(dc) - 0.5, 0.0)) < radius_cells or (dr, dc) == (0, 0)
    ]


def inflate(walls: np.ndarray, radius_cells: float) -> np.ndarray:
    """Cells whose centre is nearer than `radius_cells` (in cell widths) to a wall cell; off-grid is wall."""
    offsets = _disc_offsets(radius_cells)
    reach = max(max(abs(dr), abs(dc)) for dr, dc in offsets)
    rows, cols = walls.shape
    padded = np.pad(walls, reach, constant_values=True)
    out = np.zeros_like(walls)
    for dr, dc in offsets:
        out |= padded[reach + dr : reach + dr + rows, reach + dc : reach + dc + cols]
    return out


def _cells_at(shape: tuple[int, int], factor: int) -> int:
    return -(-shape[0] // factor) * -(-shape[1] // factor)


def _fitting_cell_size(shape: tuple[int, int], meters_per_pixel: float, factor: int) -> float:
    """The smallest cell size in whole centimetres whose grid holds at most MAX_GRID_CELLS cells."""
    fits = max(factor + 1, math.ceil(factor * math.sqrt(_cells_at(shape, factor) / MAX_GRID_CELLS)))
    while _cells_at(shape, fits) > MAX_GRID_CELLS:
        fits += 1
    size_cm = math.ceil(fits * meters_per_pixel * 100)
    while _pixels_per_cell(size_cm / 100, meters_per_pixel) < fits:
        size_cm += 1
    return size_cm / 100


def _pixels_per_cell(cell_size_m: float, meters_per_pixel: float) -> int:
    return max(1, round(cell_size_m / meters_per_pixel))


def _metres(name: str, value: float, zero_ok: bool = False) -> float:
    number = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not number or value < 0 or (value == 0 and not zero_ok):
        bound = ">= 0" if zero_ok else "> 0"
        raise ValueError(f"{name} must be a number of metres {bound}, got {value!r}")
    return float(value)


@dataclass(frozen=True, slots=True)
class CoarseGrid:
    """The plan in square cells of a whole number of map pixels; row 0 at the top, (row, col) indices.

    - `walls`: a cell holds at least one wall pixel (or runs past the plan's edge);
    - `blocked`: `walls` inflated so that every free cell's centre is at least the robot's radius
      from every wall cell: a robot centred on a free cell touches no wall.

    The cell is `pixels_per_cell` map pixels wide, the whole number nearest the requested size, so
    `cell_size_m` is that many pixels in metres (0.1992 m for 0.20 m at 0.007378 m per pixel).
    """

    walls: np.ndarray
    blocked: np.ndarray
    cell_size_m: float
    meters_per_pixel: float
    robot_radius_m: float

    @classmethod
    def from_walls(
        cls,
        fine: np.ndarray,
        meters_per_pixel: float,
        cell_size_m: float = CELL_SIZE_M,
        robot_radius_m: float = ROBOT_RADIUS_M,
    ) -> CoarseGrid:
        """The grid of the fine wall raster `fine` (bool, True = wall, as map.bin holds it).

        Raises ValueError if the grid would exceed MAX_GRID_CELLS, naming a cell size that fits.
        """
        fine = np.asarray(fine)
        if fine.ndim != 2 or fine.size == 0 or fine.dtype != np.bool_:
            raise ValueError(
                "fine: expected a non-empty 2-D boolean wall raster, "
                f"got shape {fine.shape}, dtype {fine.dtype}"
            )
        meters_per_pixel = _metres("meters_per_pixel", meters_per_pixel)
        cell_size_m = _metres("cell_size_m", cell_size_m)
        robot_radius_m = _metres("robot_radius_m", robot_radius_m, zero_ok=True)
        factor = _pixels_per_cell(cell_size_m, meters_per_pixel)
        cells = _cells_at(fine.shape, factor)
        if cells > MAX_GRID_CELLS:
            height_m, width_m = (side * meters_per_pixel for side in fine.shape)
            raise ValueError(
                f"a {width_m:.1f} m x {height_m:.1f} m plan makes {cells:,} cells of {cell_size_m:.2f} m, "
                f"more than the {MAX_GRID_CELLS:,} the robot holds: use cell_size_m = "
                f"{_fitting_cell_size(fine.shape, meters_per_pixel, factor):.2f} or more"
            )
        size = factor * meters_per_pixel
        walls = reduce_any(fine, factor)
        blocked = inflate(walls, robot_radius_m / size)
        walls.flags.writeable = False
        blocked.flags.writeable = False
        return cls(walls, blocked, size, meters_per_pixel, robot_radius_m)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        rows, cols = self.walls.shape
        return rows, cols

    @property
    def pixels_per_cell(self) -> int:
        """Map pixels along a cell's side."""
        return round(self.cell_size_m / self.meters_per_pixel)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """The (row, col) of the cell holding the point (x, y) in metres; ValueError off the grid."""
        row, col = math.floor(y / self.cell_size_m), math.floor(x / self.cell_size_m)
        rows, cols = self.shape
        if not (0 <= row < rows and 0 <= col < cols):
            raise ValueError(
                f"point ({x:.2f}, {y:.2f}) m is off the map: the grid covers x from 0 to "
                f"{cols * self.cell_size_m:.2f} m and y from 0 to {rows * self.cell_size_m:.2f} m"
            )
        return row, col

    def center_of(self, row: int, col: int) -> tuple[float, float]:
        """The (x, y) in metres of the centre of cell (row, col); ValueError off the grid."""
        rows, cols = self.shape
        if not (0 <= row < rows and 0 <= col < cols):
            raise ValueError(f"cell ({row}, {col}) is off the {rows} x {cols} grid")
        return (col + 0.5) * self.cell_size_m, (row + 0.5) * self.cell_size_m
