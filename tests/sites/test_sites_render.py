"""`rdbot map render`: a site drawn for its builder, with a planned path on request."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from rdbot.cli import main
from rdbot.sites import demo_site, load_site
from rdbot.sites.render import render_site

PATH_RED = (220, 30, 30)


def _has_colour(image: Image.Image, colour) -> int:
    return int(np.all(np.asarray(image.convert("RGB")) == colour, axis=2).sum())


def test_floor_f_is_drawn_at_the_requested_scale():
    site = demo_site()
    image = render_site(site, pixels_per_meter=10)
    # 0.007378 m per pixel, shrunk 14 times: about 9.7 picture pixels per metre, plus the header strip
    assert image.width == -(-2779 // 14) and image.height > -(-7658 // 14)
    pixels = np.asarray(image)
    dark = (pixels.sum(axis=2) < 200).mean()
    assert 0.05 < dark < 0.5  # walls are there, and most of the plan is floor


def test_a_path_is_drawn_in_red(site_folder):
    site = load_site(site_folder.write(site_folder.base))
    plain = render_site(site, 20)
    with_path = render_site(site, 20, path=[(1.1, 1.5), (8.5, 1.5), (8.5, 4.0), (5.0, 4.0)])
    assert _has_colour(plain, PATH_RED) == 0
    assert _has_colour(with_path, PATH_RED) > 100


def test_a_path_leaves_the_labels_it_crosses_readable():
    from rdbot.sites.render import _rooms

    site = demo_site()
    label = next(room for room in _rooms(site) if room.name == "F-034")
    across = [(label.x - 2.0, label.y), (label.x + 2.0, label.y)]  # straight through the room's name
    plain, crossed = (np.asarray(render_site(site, 60, path=path)) for path in ((), across))  # big letters
    scale = plain.shape[1] / site.width_m
    top = plain.shape[0] - site.height_m * scale  # the header strip above the plan
    rows = slice(round(top + (label.y - 0.6) * scale), round(top + (label.y + 0.6) * scale))
    cols = slice(round((label.x - 1.0) * scale), round((label.x + 1.0) * scale))
    window = (rows, cols)
    letters = np.all(plain[window] == label.text, axis=2)  # the strokes' cores, not their blended edges
    assert letters.sum() > 20  # the name is there
    assert _has_colour(Image.fromarray(crossed[window]), PATH_RED) > 20  # and the path passes over it
    assert np.array_equal(crossed[window][letters], plain[window][letters])  # every letter still shows


def test_cli_renders_a_site_with_a_planned_path(tmp_path, capsys):
    out = tmp_path / "floor.png"
    assert main(["map", "render", "floor-f", "-o", str(out), "--path", "F-024:kitchen", "--scale", "8"]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {out}" in printed and "path F-024:kitchen: " in printed
    with Image.open(out) as image:
        assert image.format == "PNG"
        assert _has_colour(image, PATH_RED) > 0


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--path", "F-099:kitchen"], "--path: no place 'F-099' in site floor-f"),
        (["--path", "kitchen"], "--path: expected FROM:TO"),
        (["--scale", "0"], "--scale must be a positive number"),
    ],
)
def test_cli_render_mistakes_are_one_line_errors(tmp_path, capsys, argv, words):
    assert main(["map", "render", "floor-f", "-o", str(tmp_path / "x.png"), *argv]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err


def test_cli_render_of_a_broken_site_lists_its_problems(site_folder, capsys):
    path = site_folder.write(site_folder.base.replace("marker = 3", "marker = 8"))
    assert main(["map", "render", str(path), "-o", str(site_folder.folder / "x.png")]) == 2
    assert "small.toml: room[1] (R-102): marker: no marker has id 8" in capsys.readouterr().err
