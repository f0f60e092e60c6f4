"""Camera calibration: a ChArUco board to print (true size on A4) and the camera found from photos of it.

The board's markers come from DICT_5X5_100, another dictionary than the site's (DICT_4X4_250), so
the robot never mistakes the board for a marker of the registry. `calibrate` takes photos of the
board from several angles (OpenCV's CharucoDetector, then calibrateCamera) and gives the
`CameraModel` with its RMS reprojection error; too few usable photos is a CalibrationError.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import cv2
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from rdbot.vision.camera import CameraModel
from rdbot.vision.sheets import A4_MM

SQUARES = (5, 7)  # columns, rows: portrait A4
SQUARE_M = 0.035
MARKER_M = 0.026
MIN_VIEWS = 4
MIN_CORNERS = 8  # of the board's 24 inner corners, for a photo to count


class CalibrationError(ValueError):
    """Calibration refused: the message says how many photos were usable and what to do."""


@dataclass(frozen=True, slots=True)
class Calibration:
    """The camera found, and how well: RMS reprojection error (pixels) over `views` photos."""

    camera: CameraModel
    rms_px: float
    views: int


def charuco_board() -> cv2.aruco.CharucoBoard:
    """The board `rdbot camera board` prints: 5 × 7 squares of 35 mm, markers of 26 mm (DICT_5X5_100)."""
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_100)
    return cv2.aruco.CharucoBoard(SQUARES, SQUARE_M, MARKER_M, dictionary)


def board_image(px_per_m: float) -> np.ndarray:
    """The board alone (grey, no margin), `px_per_m` pixels per metre."""
    size = (round(SQUARES[0] * SQUARE_M * px_per_m), round(SQUARES[1] * SQUARE_M * px_per_m))
    return charuco_board().generateImage(size, marginSize=0, borderBits=1)


def board_page(dpi: int = 300) -> Image.Image:
    """An A4 page with the board centred at its true size, and how to use it."""
    px = dpi / 25.4
    page = Image.new("L", (round(A4_MM[0] * px), round(A4_MM[1] * px)), 255)
    board = Image.fromarray(board_image(dpi / 0.0254))
    left, top = (page.width - board.width) // 2, round(20 * px)
    page.paste(board, (left, top))
    draw = ImageDraw.Draw(page)
    font = ImageFont.load_default(size=round(3.5 * px))
    lines = [
        f"R.D camera calibration board: squares {SQUARE_M * 1000:.0f} mm, markers {MARKER_M * 1000:.0f} mm "
        "(DICT_5X5_100)",
        "Print at actual size (100 %), stick it flat on card, check a square with a ruler.",
        f"Take {MIN_VIEWS * 3} or more photos with the robot's camera from different angles and distances,",
        "then: rdbot camera calibrate PHOTOS... -o camera.toml",
    ]
    for n, line in enumerate(lines):
        draw.text((left, top + board.height + round((6 + 5 * n) * px)), line, fill=0, font=font)
    return page


def calibrate(images: Iterable[np.ndarray]) -> Calibration:
    """The camera that took `images` (grey or BGR photos of the board, all one size)."""
    board = charuco_board()
    detector = cv2.aruco.CharucoDetector(board)
    objects, points, size, total = [], [], None, 0
    for image in images:
        total += 1
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        shape = (grey.shape[1], grey.shape[0])
        if size is not None and shape != size:
            raise CalibrationError(f"photo {total} is {shape[0]}×{shape[1]}, the first {size[0]}×{size[1]}: "
                                   "calibrate with photos of one size")
        size = shape
        corners, ids, _marker_corners, _marker_ids = detector.detectBoard(grey)
        if ids is None or len(ids) < MIN_CORNERS:
            continue
        found_objects, found_points = board.matchImagePoints(corners, ids)
        objects.append(found_objects)
        points.append(found_points)
    if len(objects) < MIN_VIEWS:
        raise CalibrationError(f"only {len(objects)} of {total} photos show the board well enough "
                               f"(at least {MIN_CORNERS} corners): need {MIN_VIEWS} or more; take more, "
                               "closer and from different angles")
    assert size is not None
    rms, matrix, dist, _rvecs, _tvecs = cv2.calibrateCamera(objects, points, size, None, None)
    camera = CameraModel(size[0], size[1], float(matrix[0, 0]), float(matrix[1, 1]), float(matrix[0, 2]),
                         float(matrix[1, 2]), tuple(float(d) for d in np.ravel(dist)), float(rms))
    return Calibration(camera, float(rms), len(objects))
