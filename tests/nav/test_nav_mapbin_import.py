"""`rdbot map import`: a scanned plan (PNG, JPEG) becomes map.bin, dark pixels walls."""

from __future__ import annotations

import numpy as np
from PIL import Image

from rdbot.cli import main
from rdbot.nav import read_map


def _plan(path, grey: np.ndarray, mode: str = "L") -> None:
    Image.fromarray(grey.astype(np.uint8), "L").convert(mode).save(path)


def _import(plan, out, *extra: str, scale: str = "0.01") -> int:
    return main(["map", "import", str(plan), "--meters-per-pixel", scale, "-o", str(out), *extra])


def test_dark_pixels_become_walls(tmp_path, capsys):
    grey = np.full((30, 45), 255, dtype=np.uint8)
    grey[0, :] = 0  # a black wall along the top
    grey[10:20, 20] = 40  # a thin dark wall, one pixel wide
    grey[25, 5] = 200  # a light smudge: not a wall
    _plan(tmp_path / "plan.png", grey)
    assert _import(tmp_path / "plan.png", tmp_path / "map.bin", scale="0.05") == 0
    assert np.array_equal(read_map(tmp_path / "map.bin"), grey < 128)
    out = capsys.readouterr().out
    assert "45 x 30 pixels" in out and "2.25 m x 1.50 m" in out and "coarse grid" in out


def test_threshold_decides_what_is_dark(tmp_path):
    _plan(tmp_path / "plan.png", np.array([[10, 100, 150, 250]], dtype=np.uint8))
    _import(tmp_path / "plan.png", tmp_path / "map.bin", "--threshold", "200")
    assert read_map(tmp_path / "map.bin").tolist() == [[True, True, True, False]]


def test_colour_jpeg_and_transparent_png(tmp_path):
    grey = np.full((16, 16), 255, dtype=np.uint8)
    grey[4:12, 4:12] = 0
    _plan(tmp_path / "plan.jpg", grey, "RGB")
    _import(tmp_path / "plan.jpg", tmp_path / "a.bin")
    assert read_map(tmp_path / "a.bin")[6:10, 6:10].all()
    rgba = np.zeros((8, 8, 4), dtype=np.uint8)  # black but fully transparent: paper
    rgba[2, 3] = (0, 0, 0, 255)  # one opaque black pixel: a wall
    Image.fromarray(rgba, "RGBA").save(tmp_path / "clear.png")
    _import(tmp_path / "clear.png", tmp_path / "b.bin")
    walls = read_map(tmp_path / "b.bin")
    assert walls.sum() == 1 and walls[2, 3]


def test_user_mistakes_are_one_line_errors(tmp_path, capsys):
    notes = tmp_path / "notes.png"
    notes.write_text("not a picture")
    cases = [
        ((tmp_path / "missing.png",), {}, "no such file"),
        ((notes,), {}, "not a picture"),
        ((notes,), {"scale": "0"}, "positive"),
        ((notes, "--threshold", "300"), {}, "grey level"),
    ]
    for (plan, *extra), options, words in cases:
        assert _import(plan, tmp_path / "x.bin", *extra, **options) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err
    assert not (tmp_path / "x.bin").exists()


def test_a_plan_too_big_for_the_robot_gets_a_note(tmp_path, capsys):
    _plan(tmp_path / "plan.png", np.full((300, 200), 255, dtype=np.uint8))
    assert _import(tmp_path / "plan.png", tmp_path / "map.bin", scale="0.2") == 0
    out = capsys.readouterr().out
    assert "note: " in out and "60,000 cells" in out and "use cell_size_m = 0.40 or more" in out
