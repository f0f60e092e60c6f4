"""The plan generator: geometry in metres to map.bin, deterministic, cached, and strict about doors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rdbot.nav import read_map
from rdbot.nav.mapbin import encode_map
from rdbot.sites import SiteError
from rdbot.sites.floorplan import generated_map, load_geometry, parse_geometry, rasterize
from rdbot.sites.loader import SHIPPED

FLOOR_F = SHIPPED / "floor-f" / "geometry.toml"
MPP = 0.007378

TWO_ROOMS = {
    "width_m": 4.0, "height_m": 2.0,
    "corridor": [{"name": "Hall", "box": [0.1, 0.1, 1.9, 1.9]}],
    "room": [{"name": "R-1", "box": [2.0, 0.1, 3.9, 1.9]}],
    "door": [{"between": ["Hall", "R-1"], "at": 1.0, "width": 0.8}],
}


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache" / "rdbot"


def test_spaces_are_floor_walls_are_what_is_left_and_doors_open_them():
    walls = rasterize(parse_geometry(TWO_ROOMS, "two.toml"), 0.01)
    assert walls.shape == (200, 400)
    assert not walls[100, 50] and not walls[100, 300]  # inside the hall, inside the room
    assert walls[0, :].all()  # the facade
    assert walls[:, 195].sum() == 200 - 80  # the partition, but for the door: 80 cm around y = 1.0
    assert not walls[100, 195] and walls[59, 195] and not walls[60, 195] and walls[140, 195]


def test_generation_is_deterministic(cache):
    _, geometry = load_geometry(FLOOR_F)
    first, second = rasterize(geometry, MPP), rasterize(geometry, MPP)
    assert encode_map(first) == encode_map(second)
    path = generated_map(FLOOR_F, MPP)
    assert path.parent == cache
    data = path.read_bytes()
    assert data == encode_map(first)
    path.unlink()
    assert generated_map(FLOOR_F, MPP).read_bytes() == data  # generated again, byte for byte


def test_the_cache_is_keyed_by_the_description(cache, tmp_path):
    plan = tmp_path / "site" / "geometry.toml"
    plan.parent.mkdir()
    plan.write_text(FLOOR_F.read_text())
    first = generated_map(plan, MPP)
    assert generated_map(plan, MPP) == first
    plan.write_text(FLOOR_F.read_text().replace('at = 26.3', 'at = 27.0', 1))
    second = generated_map(plan, MPP)
    assert second != first and not np.array_equal(read_map(second), read_map(first))
    assert generated_map(plan, 0.01) not in (first, second)


def _problems(document) -> tuple[str, ...]:
    with pytest.raises(SiteError) as caught:
        parse_geometry(document, "plan.toml")
    return caught.value.problems


def _room(box, name="R-1"):
    return {"room": [{"name": name, "box": box}]}


def _door(*between, at=1.0):
    return {"door": [{"between": list(between), "at": at}]}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_door("Hall", "Lobby"), "plan.toml: door[0]: between: no corridor or room named 'Lobby'"),
        (_door("Hall", "R-1", at=1.7), "runs past the wall they share (y from 0.1 to 1.9)"),
        (_room([2.0, 0.1, 5.0, 1.9]), "plan.toml: room[0] (R-1): box: [2.0, 0.1, 5.0, 1.9] runs outside"),
        (_room([1.0, 0.1, 3.9, 1.9]), "'Hall' and 'R-1': they overlap"),
        (_room([3.0, 0.1, 3.9, 1.9]), "the wall between them is 1.10 m thick"),
        (_room([3.0, 0.1, 2.0, 1.9]), "x0 < x1 and y0 < y1"),
        (_room([2.0, 0.1, 3.9, 1.9], "Hall"), "plan.toml: room[0] (Hall): duplicate name"),
        ({"windows": 3}, "plan.toml: windows: unknown key"),
    ],
)
def test_bad_geometry_names_the_entry_and_the_fix(change, message):
    problems = _problems({**TWO_ROOMS, **change})
    assert any(message in problem for problem in problems), problems


def test_a_door_needs_a_shared_wall_not_a_corner():
    (problem,) = _problems({**TWO_ROOMS, **_room([2.0, 2.0, 3.9, 3.9]), "height_m": 4.0})
    assert problem.endswith("they only meet at a corner: a door needs a wall they both face")
