"""A bad site is refused with one message per problem, each naming the file and the key."""

from __future__ import annotations

import math

import pytest

from rdbot.sites import SiteError, load_site


def _problems(path) -> tuple[str, ...]:
    with pytest.raises(SiteError) as caught:
        load_site(path)
    assert str(caught.value) == "\n".join(caught.value.problems)
    return caught.value.problems


def test_the_small_site_itself_loads(site_folder):
    site = load_site(site_folder.write(site_folder.base))
    assert site.name == "small" and sorted(site.markers) == [1, 2, 3]
    assert site.markers[2].facing == pytest.approx(-math.pi / 2)
    assert (site.markers[2].pose.x, site.markers[2].pose.y) == pytest.approx((5.0, 2.1))
    assert site.markers[2].pose.theta == pytest.approx(math.pi / 2)  # facing the marker
    assert site.rooms["R-102"].pin == "0102"
    assert site.home_markers == frozenset({0, 1})


def test_missing_map(site_folder):
    (site_folder.folder / "map.bin").unlink()
    (message,) = _problems(site_folder.write(site_folder.base))
    assert message.startswith("small.toml: map: file not found: ") and message.endswith("map.bin")


def test_unreadable_map(site_folder):
    (site_folder.folder / "map.bin").write_bytes(b"\x01\x00")
    (message,) = _problems(site_folder.write(site_folder.base))
    assert message.startswith("small.toml: map: ") and "too short" in message


def test_marker_outside_the_map(site_folder):
    text = site_folder.base.replace("x = 5.0\ny = 3.1", "x = 12.5\ny = 3.1")
    assert _problems(site_folder.write(text)) == (
        "small.toml: marker[2] (id 3): at (12.50, 3.10), outside the map (x 0 to 10.00 m, y 0 to 6.00 m)",
    )


def test_marker_inside_a_wall(site_folder):
    text = site_folder.base.replace("y = 3.1\n", "y = 3.05\n")
    (message,) = _problems(site_folder.write(text))
    assert message.startswith("small.toml: marker[2] (id 3): inside a wall at (5.00, 3.05)")


def test_marker_facing_into_its_own_wall(site_folder):
    text = site_folder.base.replace('facing = "south"', 'facing = "north"')
    (message,) = _problems(site_folder.write(text))
    assert message.startswith("small.toml: marker[2] (id 3): inside a wall at (5.00, 3.10)")


def test_calibrated_pose_too_close_to_a_wall(site_folder):
    text = site_folder.base.replace("kitchen_marker = 1\n", "kitchen_marker = 1\nreading_distance_m = 0.1\n")
    problems = _problems(site_folder.write(text))
    assert len(problems) == 3  # every marker's pose is now 10 cm from its wall
    assert problems[0].startswith(
        "small.toml: marker[0] (id 1): its calibrated pose (0.30, 1.50) is within the robot's radius (0.22 m)"
    )


def test_pose_override_fixes_it(site_folder):
    text = site_folder.base.replace("kitchen_marker = 1\n", "kitchen_marker = 1\nreading_distance_m = 0.1\n")
    for marker_id, pose in ((1, "[1.0, 1.5, 180]"), (2, "[5.0, 2.0, 90]"), (3, "[5.0, 4.0, -90]")):
        text = text.replace(f"id = {marker_id}\n", f"id = {marker_id}\npose = {pose}\n")
    site = load_site(site_folder.write(text))
    assert site.markers[1].pose.theta == pytest.approx(math.pi)
    assert site.markers[3].pose.theta == pytest.approx(-math.pi / 2)


def test_room_naming_an_unknown_marker(site_folder):
    text = site_folder.base.replace('name = "R-102"\nmarker = 3', 'name = "R-102"\nmarker = 7')
    assert _problems(site_folder.write(text)) == (
        "small.toml: room[1] (R-102): marker: no marker has id 7; add it as a [[marker]] first",
    )


def test_duplicate_ids_and_names(site_folder):
    text = site_folder.base.replace("id = 3", "id = 2").replace('"R-102"', '"R-101"')
    problems = _problems(site_folder.write(text))
    assert problems == (
        "small.toml: marker[2] (id 2): duplicate id: marker[1] (id 2) has it too; every marker needs its own",
        "small.toml: room[1] (R-101): duplicate room name; every room needs its own",
    )


def test_every_problem_is_reported_at_once(site_folder):
    (site_folder.folder / "map.bin").unlink()
    text = (
        site_folder.base.replace("meters_per_pixel = 0.02", "meters_per_pixel = -1")
        .replace("kitchen_marker = 1", "kitchen_marker = 9\nspeed = 3")
        .replace("id = 3", "id = 300")
        .replace('facing = "east"', 'facing = "up"')
        .replace('name = "R-101"\nmarker = 2', 'name = "R-101"\nmarker = 2\npin = "12"')
    )
    problems = _problems(site_folder.write(text))
    expected = [
        "small.toml: speed: unknown key",
        "small.toml: meters_per_pixel: expected a number above 0, got -1",
        "small.toml: marker[0] (id 1): facing: expected the direction",
        "small.toml: marker[2]: id: expected a whole number from 0 to 249, got 300",
        "small.toml: room[0] (R-101): pin: expected a string of 4 to 8 digits, got '12'",
        "small.toml: room[1] (R-102): marker: no marker has id 3",
        "small.toml: kitchen_marker: no marker has id 9",
        "small.toml: map: file not found: ",
    ]
    assert len(problems) == len(expected)
    for message, start in zip(problems, expected, strict=True):
        assert message.startswith(start)


def test_room_without_digits_needs_a_pin(site_folder):
    text = site_folder.base.replace('name = "R-102"', 'name = "Pharmacy"')
    (message,) = _problems(site_folder.write(text))
    assert message == (
        'small.toml: room[1] (Pharmacy): pin: the name has no digits to make the PIN from: give pin = "1234"'
    )
    site = load_site(site_folder.write(text.replace('name = "Pharmacy"', 'name = "Pharmacy"\npin = "4321"')))
    assert site.rooms["Pharmacy"].pin == "4321"


def test_two_rooms_cannot_share_a_marker(site_folder):
    text = site_folder.base.replace("marker = 3", "marker = 3\nsecond_doors = [2]")
    (message,) = _problems(site_folder.write(text))
    assert message == "small.toml: room[1] (R-102): second_doors: marker 2 is already a door of room R-101"


def test_a_room_cannot_use_the_kitchen_marker(site_folder):
    text = site_folder.base.replace('name = "R-102"\nmarker = 3', 'name = "R-102"\nmarker = 1')
    (message,) = _problems(site_folder.write(text))
    assert message == "small.toml: room[1] (R-102): marker: 1 is the kitchen marker; a room needs its own"


def test_map_or_geometry_exactly_one(site_folder):
    (message,) = _problems(site_folder.write(site_folder.base.replace('map = "map.bin"\n', "")))
    assert message.startswith("small.toml: map: give either map = ")


def test_a_grid_too_big_for_the_robot(site_folder):
    text = site_folder.base.replace("meters_per_pixel = 0.02", "meters_per_pixel = 0.2")
    problems = _problems(site_folder.write(text))
    assert problems[0].startswith("small.toml: cell_size_m: a 100.0 m x 60.0 m plan makes 150,000 cells")
    assert "use cell_size_m = 0.40 or more" in problems[0]


def test_not_toml_at_all(site_folder):
    (message,) = _problems(site_folder.write("name = \n"))
    assert message.startswith("small.toml: not valid TOML: ")


def test_settings_tables_are_kept_raw_for_their_parts(site_folder):
    text = site_folder.base + "\n[base]\ncruise_pwm = 200\n[base.pins]\nservo = 9\n[brain]\nreplan_s = 1.5\n"
    site = load_site(site_folder.write(text))
    assert site.base_settings == {"cruise_pwm": 200, "pins": {"servo": 9}}
    assert site.brain_settings == {"replan_s": 1.5} and site.sim_settings == {}
    (message,) = _problems(site_folder.write(site_folder.base.replace("name = ", "sim = 3\nname = ", 1)))
    assert message.startswith("small.toml: sim: expected a table")


_SCALE = "meters_per_pixel = 0.02\n"


@pytest.mark.parametrize("value, expected", [
    ("0", "expected a number above 0, got 0"),
    ('"15 cm"', "expected a number, got '15 cm'"),
    ("15", "expected the printed black square's side in metres, 0.02 to 1.0, got 15.0"),
])
def test_marker_side_must_be_a_printed_size(site_folder, value, expected):
    text = site_folder.base.replace(_SCALE, f"{_SCALE}marker_side_m = {value}\n")
    (message,) = _problems(site_folder.write(text))
    assert message.startswith(f"small.toml: marker_side_m: {expected}")


def test_marker_side_defaults_to_floor_f_markers(site_folder):
    assert load_site(site_folder.write(site_folder.base)).marker_side_m == 0.15
    text = site_folder.base.replace(_SCALE, f"{_SCALE}marker_side_m = 0.2\n")
    assert load_site(site_folder.write(text)).marker_side_m == 0.2
