"""The distance transform is exact, and rays and clearances agree with the raster they come from."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.ndimage import distance_transform_edt

from rdbot.sim.floor import Floor
from rdbot.sim.kernels.edt import distance_transform
from rdbot.sim.scenery.obstacles import Box, Disc


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.floats(0.01, 0.5), st.integers(0, 2**32 - 1))
def test_distance_transform_matches_scipy(rows, cols, density, seed):
    blocked = np.random.default_rng(seed).random((rows, cols)) < density
    blocked[seed % rows, seed % cols] = True
    assert np.allclose(distance_transform(blocked), distance_transform_edt(~blocked))


def test_distance_transform_refuses_a_raster_without_walls():
    with pytest.raises(ValueError, match="at least one wall"):
        distance_transform(np.zeros((3, 3), dtype=bool))


def _exact(walls: np.ndarray, mpp: float, x: float, y: float, angle: float, max_range: float) -> float:
    """The independent answer: intersect the ray with every wall pixel's square (slab method)."""
    rows, cols = np.nonzero(walls)
    dx, dy = math.cos(angle), math.sin(angle)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.stack([(cols * mpp - x) / dx, ((cols + 1) * mpp - x) / dx])
        ty = np.stack([(rows * mpp - y) / dy, ((rows + 1) * mpp - y) / dy])
    enter = np.maximum(tx.min(axis=0), ty.min(axis=0))
    leave = np.minimum(tx.max(axis=0), ty.max(axis=0))
    crossed = leave >= np.maximum(enter, 0.0)
    return float(min(max_range, np.maximum(enter[crossed], 0.0).min(initial=max_range)))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_rays_hit_the_first_wall_pixel_exactly_and_never_pass_a_thin_wall(seed):
    rng = np.random.default_rng(seed)
    mpp = 0.01
    walls = np.zeros((300, 300), dtype=bool)
    for _ in range(6):  # thin walls (1 pixel) at random angles, and blocks
        a, b = rng.uniform(0, 3, 2), rng.uniform(0, 3, 2)
        for t in np.linspace(0, 1, 800):
            p = a + t * (b - a)
            walls[int(p[1] / mpp), int(p[0] / mpp)] = True
    walls[:, :2] = walls[:, -2:] = walls[:2, :] = walls[-2:, :] = True
    floor = Floor(walls, mpp, field_cell_m=0.02)
    errors = []
    while len(errors) < 30:
        x, y = rng.uniform(0.1, 2.9, 2)
        if floor.wall_distance(x, y) < 0.03:
            continue
        angle = rng.uniform(-math.pi, math.pi)
        errors.append(floor.cast(x, y, angle, 2.0) - _exact(walls, mpp, x, y, angle, 2.0))
    assert np.abs(errors).max() <= 1e-9


def test_obstacles_are_seen_by_rays_and_clearance(corridor):
    floor = Floor(corridor.walls, corridor.meters_per_pixel, [Box(10.0, 1.1, 1.0, 0.6), Disc(15.0, 1.1, 0.2)])
    assert floor.cast(5.0, 1.1, 0.0, 10.0) == pytest.approx(4.5, abs=0.005)
    assert floor.cast(12.0, 1.1, 0.0, 10.0) == pytest.approx(2.8, abs=0.005)
    assert floor.clearance(10.0, 0.6) == pytest.approx(0.2, abs=0.005)  # the box's side is at y = 0.8
    assert corridor.cast(5.0, 1.1, 0.0, 10.0) == 10.0  # the plain floor has no obstacle


def test_walls_are_measured_to_a_centimetre(corridor):
    for y in (0.5, 0.8, 1.0, 1.6):
        assert corridor.wall_distance(5.0, y) == pytest.approx(min(y - 0.2, 2.0 - y), abs=0.011)
    assert corridor.wall_distance(5.0, 0.1) < 0  # inside the wall
    assert corridor.wall_distance(-1.0, 1.0) < 0  # off the map counts as a wall


def test_the_field_is_computed_once_per_raster(corridor):
    first = Floor(corridor.walls, corridor.meters_per_pixel, [Disc(5.0, 1.0, 0.3)])
    again = Floor(corridor.walls.copy(), corridor.meters_per_pixel)
    assert again.field is first.field


def test_bad_rasters_and_obstacles_get_clear_errors():
    with pytest.raises(ValueError, match="bool raster"):
        Floor(np.zeros((4, 4), dtype=np.uint8), 0.01)
    with pytest.raises(ValueError, match="meters_per_pixel"):
        Floor(np.ones((4, 4), dtype=bool), 0)
    with pytest.raises(ValueError, match="Box.width"):
        Box(1.0, 1.0, 1.0, -0.5)
    with pytest.raises(ValueError, match="Disc or a Box"):
        Floor(np.ones((4, 4), dtype=bool), 0.01, ["trolley"])
