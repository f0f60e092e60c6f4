"""`rdbot camera board` and `rdbot camera calibrate`: the board at true size, and a camera's focal
length recovered from synthetic photos of it."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from rdbot.cli import main
from rdbot.vision import CameraModel, load_camera
from rdbot.vision.board import SQUARE_M, SQUARES, board_image, charuco_board
from rdbot.vision.render import Look, render_planes

TRUTH = CameraModel(640, 480, 610.0, 606.0, 318.0, 243.0)


def _photos(folder, count: int, seed: int = 2) -> list[str]:
    """Photos of the board (true size) from `count` random poses 0.45-0.8 m away, by TRUTH."""
    texture = board_image(2000)
    width, height = SQUARES[0] * SQUARE_M, SQUARES[1] * SQUARE_M
    board = np.array([[-width / 2, -height / 2, 0], [width / 2, -height / 2, 0], [width / 2, height / 2, 0],
                      [-width / 2, height / 2, 0]])
    rng = np.random.default_rng(seed)
    paths = []
    for k in range(count):
        turn, _ = cv2.Rodrigues(rng.uniform([-0.6, -0.6, -0.3], [0.6, 0.6, 0.3]))
        place = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.45, 0.8)])
        look = Look(noise=2, blur_px=0.5, gain=float(rng.uniform(0.8, 1.1)))
        photo = render_planes(TRUTH, [(texture, board @ turn.T + place)], np.full((480, 640), 200, np.uint8),
                              look, rng)
        paths.append(str(folder / f"board-{k:02d}.png"))
        cv2.imwrite(paths[-1], photo)
    return paths


def test_calibration_recovers_the_focal_length_within_2_percent(tmp_path, capsys):
    out = tmp_path / "camera.toml"
    assert main(["camera", "calibrate", *_photos(tmp_path, 12), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "RMS reprojection error" in printed and "over 12 photos" in printed
    camera = load_camera(out)
    assert camera.fx == pytest.approx(TRUTH.fx, rel=0.02) and camera.fy == pytest.approx(TRUTH.fy, rel=0.02)
    assert (camera.cx, camera.cy) == (pytest.approx(TRUTH.cx, abs=8), pytest.approx(TRUTH.cy, abs=8))
    assert camera.rms_px is not None and camera.rms_px < 0.5


def test_too_few_usable_photos_is_refused_in_one_line(tmp_path, capsys):
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((480, 640), 128, np.uint8))
    out = tmp_path / "camera.toml"
    assert main(["camera", "calibrate", *_photos(tmp_path, 2), str(blank), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "only 2 of 3 photos show the board well enough" in err and err.count("\n") == 1
    assert not out.exists()
    assert main(["camera", "calibrate", str(tmp_path / "none.png"), "-o", str(out)]) == 2
    assert "none.png: no such file" in capsys.readouterr().err  # and no OpenCV warning on the way
    text = tmp_path / "notes.png"
    text.write_text("not a picture")
    assert main(["camera", "calibrate", str(text), "-o", str(out)]) == 2
    assert "not an image OpenCV can read" in capsys.readouterr().err


def test_the_board_pdf_is_true_size(tmp_path):
    pdfium = pytest.importorskip("pypdfium2")
    out = tmp_path / "board.pdf"
    assert main(["camera", "board", "-o", str(out)]) == 0
    document = pdfium.PdfDocument(out)
    page = np.asarray(document[0].render(scale=300 / 72).to_pil().convert("L"))
    document.close()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(charuco_board()).detectBoard(page)
    assert ids is not None and len(ids) == (SQUARES[0] - 1) * (SQUARES[1] - 1)
    by_id = dict(zip(ids.ravel().tolist(), corners.reshape(-1, 2), strict=True))
    across_mm = np.linalg.norm(by_id[3] - by_id[0]) / 300 * 25.4  # corners 0 and 3: three squares apart
    assert across_mm == pytest.approx(3 * SQUARE_M * 1000, abs=1.0)
