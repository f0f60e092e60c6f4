"""The coarse grid (SPEC §3): any wall pixel blocks its cell, walls inflated by the robot's radius."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.nav import MAX_GRID_CELLS, CoarseGrid

MPP = 0.05  # metres per pixel of the small test maps: 4 pixels per 0.20 m cell


def _distances_to_walls(fine: np.ndarray, points: np.ndarray, mpp: float) -> np.ndarray:
    """For each (x, y) point, metres to the nearest wall pixel's square or to the outside of the map."""
    height, width = fine.shape
    rows, cols = np.nonzero(fine)
    x, y = points[:, :1], points[:, 1:]
    dx = np.maximum(np.maximum(cols * mpp - x, x - (cols + 1) * mpp), 0)
    dy = np.maximum(np.maximum(rows * mpp - y, y - (rows + 1) * mpp), 0)
    to_walls = np.hypot(dx, dy).min(axis=1) if rows.size else np.full(len(points), np.inf)
    to_edge = np.minimum.reduce([x[:, 0], y[:, 0], width * mpp - x[:, 0], height * mpp - y[:, 0]])
    return np.minimum(to_walls, to_edge)


def _centres(grid: CoarseGrid, mask: np.ndarray) -> np.ndarray:
    return np.array([grid.center_of(r, c) for r, c in zip(*np.nonzero(mask), strict=True)]).reshape(-1, 2)


def test_a_one_pixel_wall_blocks_its_cell():
    fine = np.zeros((100, 100), dtype=bool)
    fine[55, 37] = True  # 1 cm of wall, at 0.01 m per pixel
    grid = CoarseGrid.from_walls(fine, 0.01, cell_size_m=0.20, robot_radius_m=0.0)
    assert grid.shape == (5, 5)
    expected = np.zeros((5, 5), dtype=bool)
    expected[2, 1] = True
    assert np.array_equal(grid.walls, expected)
    assert np.array_equal(grid.blocked, expected)


def test_cells_are_a_whole_number_of_pixels():
    grid = CoarseGrid.from_walls(np.zeros((300, 200), dtype=bool), 0.007378)
    assert grid.pixels_per_cell == 27
    assert grid.cell_size_m == pytest.approx(27 * 0.007378)
    assert grid.shape == (12, 8)  # 300 / 27 and 200 / 27, rounded up


def test_area_past_the_edge_of_the_plan_is_wall():
    fine = np.zeros((10, 10), dtype=bool)  # 10 pixels: two full cells and half a cell
    grid = CoarseGrid.from_walls(fine, MPP, robot_radius_m=0.0)
    assert grid.walls[:, 2].all() and grid.walls[2, :].all()
    assert not grid.walls[:2, :2].any()


def test_inflation_keeps_the_robot_off_the_walls():
    fine = np.zeros((40, 40), dtype=bool)  # 2 m x 2 m
    fine[:, 20] = True  # a wall down the middle
    grid = CoarseGrid.from_walls(fine, MPP, robot_radius_m=0.22)
    assert grid.walls[:, 5].all() and not grid.walls[:, 4].any()
    assert grid.blocked[:, 4:7].all()  # the wall and the cell each side of it
    assert not grid.blocked[1:-1, 2].any() and not grid.blocked[1:-1, 8].any()


@settings(max_examples=60, deadline=None)
@given(st.data(), st.sampled_from([0.0, 0.1, 0.22, 0.35]))
def test_free_cells_have_the_robots_clearance_and_only_near_walls_are_blocked(data, radius):
    height, width = data.draw(st.integers(4, 36)), data.draw(st.integers(4, 36))
    pixel = st.tuples(st.integers(0, height - 1), st.integers(0, width - 1))
    pixels = data.draw(st.lists(pixel, max_size=25))
    fine = np.zeros((height, width), dtype=bool)
    fine[tuple(np.array(pixels, dtype=int).reshape(-1, 2).T)] = True
    grid = CoarseGrid.from_walls(fine, MPP, robot_radius_m=radius)
    free = _centres(grid, ~grid.blocked)
    if len(free):
        assert _distances_to_walls(fine, free, MPP).min() >= radius - 1e-9
    blocked = _centres(grid, grid.blocked)
    if len(blocked):
        assert _distances_to_walls(fine, blocked, MPP).max() < radius + grid.cell_size_m * math.sqrt(2) + 1e-9


def test_point_and_cell_conversions():
    grid = CoarseGrid.from_walls(np.zeros((40, 60), dtype=bool), MPP)
    assert grid.cell_of(0.0, 0.0) == (0, 0)
    assert grid.cell_of(2.95, 1.05) == (5, 14)
    assert grid.center_of(5, 14) == pytest.approx((2.9, 1.1))
    for row, col in [(0, 0), (9, 14), (3, 7)]:
        assert grid.cell_of(*grid.center_of(row, col)) == (row, col)
    with pytest.raises(ValueError, match=r"\(3.10, 0.50\) m is off the map"):
        grid.cell_of(3.1, 0.5)
    with pytest.raises(ValueError, match="off the map"):
        grid.cell_of(-0.01, 0.5)
    with pytest.raises(ValueError, match="off the 10 x 15 grid"):
        grid.center_of(10, 0)


def test_more_than_50000_cells_is_refused_with_a_cell_size_that_fits():
    fine = np.zeros((2100, 2600), dtype=bool)  # 42 m x 52 m at 2 cm per pixel
    with pytest.raises(ValueError) as caught:
        CoarseGrid.from_walls(fine, 0.02, cell_size_m=0.20)
    message = str(caught.value)
    assert "52.0 m x 42.0 m" in message and "54,600 cells" in message and "50,000" in message
    assert "use cell_size_m = 0.22 or more" in message
    grid = CoarseGrid.from_walls(fine, 0.02, cell_size_m=0.22)
    assert grid.walls.size <= MAX_GRID_CELLS
    with pytest.raises(ValueError, match="cells"):
        CoarseGrid.from_walls(fine, 0.02, cell_size_m=0.21)


def test_exactly_50000_cells_is_accepted():
    grid = CoarseGrid.from_walls(np.zeros((250, 200), dtype=bool), 0.2, cell_size_m=0.2)
    assert grid.shape == (250, 200) and grid.walls.size == MAX_GRID_CELLS


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"meters_per_pixel": 0}, "meters_per_pixel must be a number of metres > 0"),
        ({"meters_per_pixel": MPP, "cell_size_m": -1}, "cell_size_m"),
        ({"meters_per_pixel": MPP, "robot_radius_m": float("nan")}, "robot_radius_m must be .* >= 0"),
    ],
)
def test_bad_figures_name_the_argument(kwargs, words):
    with pytest.raises(ValueError, match=words):
        CoarseGrid.from_walls(np.zeros((8, 8), dtype=bool), **kwargs)


def test_fine_raster_must_be_a_boolean_2d_array():
    with pytest.raises(ValueError, match="boolean wall raster"):
        CoarseGrid.from_walls(np.zeros((8, 8), dtype=np.uint8), MPP)


def test_the_grid_is_a_read_only_value():
    grid = CoarseGrid.from_walls(np.zeros((8, 8), dtype=bool), MPP)
    with pytest.raises(ValueError):
        grid.blocked[0, 0] = True
    with pytest.raises(dataclasses.FrozenInstanceError):
        grid.cell_size_m = 1.0
