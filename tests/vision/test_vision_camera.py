"""Camera models: the default pinhole, calibration files, and impossible values refused by field."""

from __future__ import annotations

import pytest

from rdbot.vision import CameraError, CameraModel, load_camera

GOOD = """[camera]
width = 640
height = 480
fx = 500.0
fy = 502.0
cx = 321.0
cy = 239.5
distortion = [0.1, -0.2, 0.0, 0.0, 0.05]
"""


def test_default_pinhole_has_60_degrees_across():
    camera = CameraModel.pinhole(640, 480)
    assert camera.hfov_deg == pytest.approx(60.0)
    assert (camera.cx, camera.cy, camera.fx) == (320.0, 240.0, pytest.approx(554.256, abs=1e-3))


def test_a_calibration_file_round_trips(tmp_path):
    path = tmp_path / "camera.toml"
    path.write_text(GOOD)
    camera = load_camera(path)
    assert (camera.fx, camera.fy, camera.distortion[0]) == (500.0, 502.0, 0.1)
    path.write_text(camera.to_toml())
    assert load_camera(path) == camera
    half = camera.at_size(320, 240)
    assert (half.fx, half.cx, half.cy) == (250.0, 160.5, 119.75)


@pytest.mark.parametrize("old, new, expected", [
    ("fx = 500.0", "fx = 0", "camera fx: expected a focal length above 0 pixels, got 0"),
    ("fy = 502.0", "fy = -3.0", "camera fy: expected a focal length above 0 pixels, got -3.0"),
    ("width = 640", "width = 0", "camera width: expected whole pixels from 16 to 16384, got 0"),
    ("height = 480", "height = 480.5", "camera height: expected whole pixels from 16 to 16384, got 480.5"),
    ("cx = 321.0", "cx = 700.0", "camera cx: expected a principal point inside the image (0 to 640 pixels)"),
    ("distortion = [0.1, -0.2, 0.0, 0.0, 0.05]", "distortion = [0.1]", "camera distortion: expected 4, 5"),
    ("fx = 500.0\n", "", "camera: missing fx; expected width, height"),
    ("fx = 500.0", "fx = 500.0\nfocal = 3", "camera: unknown key 'focal'"),
    ("[camera]", "[cam]", "expected a [camera] table"),
    ("fx = 500.0", "fx = ", "not a TOML file"),
])
def test_impossible_values_are_refused_with_the_field_named(tmp_path, old, new, expected):
    path = tmp_path / "camera.toml"
    path.write_text(GOOD.replace(old, new))
    with pytest.raises(CameraError) as caught:
        load_camera(path)
    assert str(caught.value).startswith(f"{path}: ") and expected in str(caught.value)


def test_a_missing_file_is_one_sentence(tmp_path):
    with pytest.raises(CameraError, match="cannot read the camera file"):
        load_camera(tmp_path / "nope.toml")
