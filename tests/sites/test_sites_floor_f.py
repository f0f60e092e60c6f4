"""The demonstration site floor-f: it loads, it is coherent, and every room is reachable from the kitchen."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import ndimage

from rdbot.geometry import Pose
from rdbot.nav import MAX_GRID_CELLS
from rdbot.sites import SiteError, UnknownPlace, demo_site, resolve_site
from rdbot.sites.loader import SHIPPED

# The first deployment's registry (data/floor-f-original.toml): id -> (x, y)
ORIGINAL = {
    41: (7.45, 0.86), 42: (7.39, 1.31), 34: (8.16, 14.28), 134: (8.08, 17.73), 33: (7.97, 21.30),
    32: (18.39, 36.88), 30: (15.34, 51.49), 29: (13.22, 54.30), 129: (3.45, 54.25), 28: (1.34, 41.77),
    27: (1.48, 48.54), 127: (15.41, 44.43), 26: (1.48, 51.21), 25: (1.48, 48.54), 125: (15.07, 48.71),
    24: (1.44, 51.32), 201: (7.78, 6.26), 202: (8.10, 11.16), 203: (7.89, 20.45), 204: (8.69, 34.85),
    205: (10.86, 35.64), 206: (16.76, 35.79), 207: (10.99, 37.02), 208: (15.20, 38.33), 209: (15.26, 53.16),
    210: (15.10, 35.89), 211: (1.29, 55.49), 212: (1.34, 39.31), 213: (1.46, 5.90),
}
MOVED = {27, 24, 129, 201, 204, 210}  # the moves site.toml explains
ROOMS = ["F-041", "F-042", "F-034", "F-033", "F-032", "F-030", "F-028", "F-027", "F-026", "F-025", "F-024"]


@pytest.fixture(scope="module")
def site():
    return demo_site()


def test_floor_f_is_the_first_deployments_floor(site):
    assert site.name == "floor-f"
    assert sorted(site.markers) == sorted(ORIGINAL)
    assert sorted(site.rooms) == sorted(ROOMS)
    assert site.kitchen_marker == 29 and site.home_markers == frozenset({0, 29})
    assert site.walls().shape == (7658, 2779)  # 56.5 m x 20.5 m at 0.007378 m per pixel
    assert (site.width_m, site.height_m) == pytest.approx((20.5, 56.5), abs=0.01)
    assert site.grid().walls.size <= MAX_GRID_CELLS


def test_patient_pins_follow_the_room_number(site):
    assert {name: room.pin for name, room in site.rooms.items()} == {name: "00" + name[-2:] for name in ROOMS}
    assert site.rooms["F-027"].marker_ids == (27, 127)
    assert site.room_markers["F-034"] == (34, 134) and site.room_markers["F-024"] == (24,)


def test_markers_hang_on_walls_facing_the_floor(site):
    """On a wall's face, or on a door in it: the wall goes on within a metre either side."""
    walls, scale = site.walls(), site.meters_per_pixel
    across, along = round(0.05 / scale), round(1.0 / scale)
    for marker in site.markers.values():
        row, col = round(marker.y / scale), round(marker.x / scale)
        vertical = abs(math.cos(marker.facing)) > 0.5  # facing east or west: the wall runs north-south
        rows, cols = (along, across) if vertical else (across, along)
        near = walls[max(0, row - rows) : row + rows, max(0, col - cols) : col + cols]
        assert near.any(), f"marker {marker.id} is off the wall"
        ahead = marker.x + 0.05 * math.cos(marker.facing), marker.y + 0.05 * math.sin(marker.facing)
        assert not walls[int(ahead[1] / scale), int(ahead[0] / scale)], f"marker {marker.id} faces a wall"


def test_calibrated_poses_stand_in_front_facing_the_marker(site):
    for marker in site.markers.values():
        pose = marker.pose
        assert math.hypot(pose.x - marker.x, pose.y - marker.y) == pytest.approx(site.reading_distance_m)
        assert math.atan2(marker.y - pose.y, marker.x - pose.x) == pytest.approx(pose.theta)


def test_the_originals_defects_are_resolved(site):
    points = {m.id: (m.x, m.y) for m in site.markers.values()}
    for a, b in itertools.combinations(points, 2):
        assert math.dist(points[a], points[b]) > 0.3, (a, b)
    assert math.dist(points[25], points[27]) > 1.0 and math.dist(points[24], points[26]) > 1.0
    for marker in site.markers.values():
        if marker.id not in MOVED:
            nearest = min(math.dist(ORIGINAL[marker.id], (marker.pose.x, marker.pose.y)),
                          math.dist(ORIGINAL[marker.id], (marker.x, marker.y)))
            assert nearest <= 0.6, marker.id


def _clearance_ok(site, pose: Pose) -> bool:
    """No wall pixel within the robot's radius of `pose` on the fine map."""
    walls, scale = site.walls(), site.meters_per_pixel
    reach = math.ceil(site.robot_radius_m / scale)
    row, col = round(pose.y / scale), round(pose.x / scale)
    window = walls[row - reach : row + reach + 1, col - reach : col + reach + 1]
    rr, cc = np.nonzero(window)
    return bool(np.all(np.hypot(rr - reach, cc - reach) * scale > site.robot_radius_m))


def test_every_room_is_reachable_from_the_kitchen_with_clearance(site):
    grid = site.grid()
    regions, _ = ndimage.label(~grid.blocked)  # 4-connected free cells: reachable under any 8-way rule too
    kitchen = site.markers[site.kitchen_marker].pose
    home = regions[grid.cell_of(kitchen.x, kitchen.y)]
    assert home != 0
    for marker in site.markers.values():
        assert regions[grid.cell_of(marker.pose.x, marker.pose.y)] == home, marker.id
        assert _clearance_ok(site, marker.pose), marker.id


def test_the_planner_finds_a_way_from_the_kitchen_to_every_room(site):
    from rdbot.nav import astar

    grid = site.grid()
    kitchen = site.place("kitchen").pose
    for name in ROOMS:
        goal = site.place(name).pose
        cells = astar(grid.blocked, grid.cell_of(kitchen.x, kitchen.y), grid.cell_of(goal.x, goal.y))
        assert not any(grid.blocked[cell] for cell in cells)
        straight = math.dist((kitchen.x, kitchen.y), (goal.x, goal.y)) / grid.cell_size_m
        assert len(cells) >= straight  # a real path, never a jump


def test_places_by_room_kitchen_or_marker_id(site):
    assert site.place("kitchen") is site.markers[29] and site.place("Kitchen") is site.markers[29]
    assert site.place("F-024") is site.markers[24]
    assert site.place("201") is site.markers[201]
    with pytest.raises(UnknownPlace) as caught:
        site.place("F-099")
    assert str(caught.value).startswith("no place 'F-099' in site floor-f: give a room (F-024, F-025")


def test_resolve_site_by_name_folder_or_file(site, tmp_path):
    assert resolve_site("floor-f") is site
    by_folder = resolve_site(SHIPPED / "floor-f")
    by_file = resolve_site(str(SHIPPED / "floor-f" / "site.toml"))
    assert by_folder.markers == by_file.markers == site.markers
    with pytest.raises(SiteError, match=r"no such site file.*floor-f"):
        resolve_site(tmp_path / "nowhere.toml")
    with pytest.raises(SiteError, match="no shipped site of that name"):
        resolve_site("floor-z")
