"""floor-f x 4 (rdbot.sites.tiling): it loads, holds four times the rooms and markers on four times the
area, is one floor (every room reachable from the kitchen), and comes out the same every time."""

from __future__ import annotations

import math

import pytest

from rdbot.nav import astar
from rdbot.sites import load_site
from rdbot.sites.loader import SHIPPED
from rdbot.sites.tiling import tile_site


@pytest.fixture(scope="module")
def tiled(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(cache))
        path = tile_site(SHIPPED / "floor-f", tmp_path_factory.mktemp("x4"), 2, 2)
        site = load_site(path)
        site.walls()  # the map is generated into the test's cache while the patch holds
        yield path, site


def test_four_wings_of_floor_f_hold_four_times_its_rooms_and_markers_on_four_times_its_area(tiled):
    path, site = tiled
    plain = load_site(SHIPPED / "floor-f" / "site.toml")
    assert len(site.markers) == 4 * len(plain.markers) and len(site.rooms) == 4 * len(plain.rooms)
    rows, cols = site.walls().shape
    plain_rows, plain_cols = plain.walls().shape
    assert rows * cols == pytest.approx(4 * plain_rows * plain_cols, rel=1e-3)
    assert site.kitchen_marker == plain.kitchen_marker
    assert {"F-032", "G-032", "H-032", "I-032"} <= set(site.rooms)


def test_every_room_of_every_wing_is_reachable_from_the_kitchen(tiled):
    _, site = tiled
    grid = site.grid()
    kitchen = site.place("kitchen").pose
    for name in site.rooms:
        goal = site.place(name).pose
        cells = astar(grid.blocked, grid.cell_of(kitchen.x, kitchen.y), grid.cell_of(goal.x, goal.y))
        assert cells and not any(grid.blocked[cell] for cell in cells), name
        assert len(cells) >= math.dist((kitchen.x, kitchen.y), (goal.x, goal.y)) / grid.cell_size_m


def test_the_same_site_gives_the_same_files_and_bad_requests_are_refused(tiled, tmp_path):
    path, _ = tiled
    again = tile_site(SHIPPED / "floor-f", tmp_path, 2, 2)
    assert again.read_bytes() == path.read_bytes()
    assert (tmp_path / "geometry.toml").read_bytes() == (path.parent / "geometry.toml").read_bytes()
    with pytest.raises(ValueError, match="columns and rows"):
        tile_site(SHIPPED / "floor-f", tmp_path, 0, 2)
    with pytest.raises(ValueError, match="more ids than"):
        tile_site(SHIPPED / "floor-f", tmp_path, 3, 3)
