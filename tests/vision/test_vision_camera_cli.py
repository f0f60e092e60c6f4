"""`rdbot camera --device FOLDER|VIDEO`: frames read with OpenCV, the site's markers printed."""

from __future__ import annotations

import cv2
import numpy as np

from rdbot.cli import main
from rdbot.vision import CameraModel
from rdbot.vision.render import Look, Placement, render

CAMERA = CameraModel.pinhole(640, 480)


def _frames() -> list[np.ndarray]:
    views = [[Placement(29, 1.2, -5)], [], [Placement(201, 2.0, 10, 20), Placement(77, 1.0, -15)]]
    return [cv2.cvtColor(render(CAMERA, v, 0.15, look=Look(noise=2)), cv2.COLOR_GRAY2BGR) for v in views]


def test_a_folder_of_images(tmp_path, capsys):
    for k, frame in enumerate(_frames()):
        cv2.imwrite(str(tmp_path / f"{k}.png"), frame)
    assert main(["camera", "--device", str(tmp_path), "--rate", "100"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("frame 0: #29 1.2") and "in the registry" in lines[0]
    assert lines[1].startswith("frame 2: #77 1.0") and "not in the site's registry" in lines[1]
    assert "#201 2.0" in lines[1] and lines[-1] == "3 frames, 2 with a marker"


def test_a_video_file_and_a_frame_limit(tmp_path, capsys):
    video = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 5, (640, 480))
    for frame in _frames() * 2:
        writer.write(frame)
    writer.release()
    assert main(["camera", "--device", str(video), "--rate", "100", "--frames", "4"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == "4 frames, 3 with a marker" and "frame 3: #29" in out


def test_bad_devices_and_files_are_one_line(tmp_path, capsys):
    assert main(["camera", "--device", str(tmp_path / "nothing")]) == 2
    assert "no such camera number, video file or folder" in capsys.readouterr().err
    assert main(["camera", "--device", str(tmp_path)]) == 2
    assert "no images in this folder" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera]\nwidth = 640\nheight = 480\nfx = 0\nfy = 1\ncx = 1\ncy = 1\n")
    (tmp_path / "a.png").write_bytes(cv2.imencode(".png", _frames()[0])[1].tobytes())
    assert main(["camera", "--device", str(tmp_path), "--camera-file", str(bad)]) == 2
    assert "camera fx: expected a focal length above 0 pixels, got 0" in capsys.readouterr().err
