"""Markers in a frame: OpenCV's ArUco detector (DICT_4X4_250), then each one's pose by IPPE.

`detect(image, camera, marker_side_m)` reduces each marker to what the brain takes, in the
conventions of `rdbot.geometry.Detection` (and of GET /aruco, in degrees):

- range_m: camera to the marker's centre, metres, in the floor plane (the camera held level);
- bearing_deg: the centre's direction, clockwise (to the right in the image) from the optical axis;
- yaw_deg: the marker's turn, 0 when it faces the camera squarely, clockwise seen from above; the
  marker's facing on the map is then heading + 180° + yaw.

A small marker's turn is ambiguous (IPPE finds two poses that fit its four corners almost equally
well): the better fit is the sighting's `yaw_deg`, the other is `other_yaw_deg`. The detector's
parameters are stricter than OpenCV's defaults, which now and then decode an id from text, tiles
or a dark rectangle: no bit error is corrected, the border must be clean, and the outline must be
a crisp quadrilateral at least `MIN_SIDE_PX` pixels a side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from rdbot.vision.camera import CameraModel

DICTIONARY = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_250)
MIN_SIDE_PX = 12.0
"""A marker whose shortest side in the frame is shorter than this is not reported (too few pixels per bit)."""
MAX_REPROJECTION_PX = 2.0
"""A pose whose corners land farther than this (RMS, pixels) from the detected ones is not reported."""

_CELLS, _CELL_PX = 6, 8  # the marker's cells (4 bits and the border each way), pixels per cell in the check
_MIN_CONTRAST = 25.0  # grey levels between the border's black and the whitest bit
_MAX_GREY_CELL = 0.25  # a cell's mean may sit this far (a fraction of the contrast) from black or white


def detector_parameters() -> cv2.aruco.DetectorParameters:
    """The detector's parameters (see the module's docstring for why they differ from OpenCV's)."""
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.cornerRefinementWinSize = 4
    params.cornerRefinementMaxIterations = 50
    params.cornerRefinementMinAccuracy = 0.01
    params.errorCorrectionRate = 0.0
    params.maxErroneousBitsInBorderRate = 0.1
    params.minOtsuStdDev = 20.0
    return params


_DETECTOR = cv2.aruco.ArucoDetector(DICTIONARY, detector_parameters())


@dataclass(frozen=True, slots=True)
class MarkerSighting:
    """One marker in one frame: its id, corners (4×2 pixels: top-left, top-right, bottom-right,
    bottom-left of the printed square) and pose, reduced as the module's docstring says."""

    marker_id: int
    corners: tuple[tuple[float, float], ...]
    range_m: float
    bearing_deg: float
    yaw_deg: float
    other_yaw_deg: float
    reprojection_px: float


def detect(image: np.ndarray, camera: CameraModel | None, marker_side_m: float) -> list[MarkerSighting]:
    """Every DICT_4X4_250 marker in a BGR or grey frame, nearest first.

    `camera` None: the default pinhole at the frame's size; otherwise the model scaled to it
    (CameraError if the frame has another shape). `marker_side_m`: the printed black square's side.
    """
    if not (math.isfinite(marker_side_m) and marker_side_m > 0):
        raise ValueError(f"marker_side_m: expected the printed square's side in metres, above 0, "
                         f"got {marker_side_m!r}")
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    height, width = grey.shape
    corners, ids, _rejected = _DETECTOR.detectMarkers(grey)
    if ids is None or not len(ids):
        return []  # before the camera model: a frame too small for one (a few pixels) holds no marker
    model = CameraModel.pinhole(width, height) if camera is None else camera.at_size(width, height)
    matrix, dist = model.matrix(), model.dist_coeffs()
    half = marker_side_m / 2
    square = np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]],
                      dtype=np.float64)
    found = []
    for quad, marker_id in zip(corners, ids.ravel().tolist(), strict=True):
        points = quad.reshape(4, 2).astype(np.float64)
        sides = np.linalg.norm(points - np.roll(points, 1, axis=0), axis=1)
        if sides.min() < MIN_SIDE_PX or not _cells_clean(grey, points):
            continue
        sighting = _pose(int(marker_id), points, square, matrix, dist)
        if sighting is not None:
            found.append(sighting)
    return sorted(found, key=lambda s: s.range_m)


def _cells_clean(grey: np.ndarray, points: np.ndarray) -> bool:
    """Whether each of the marker's 6×6 cells is plainly black or plainly white, as printed ones are.

    Text on a dark plate decodes now and then (a white blob in a black square is marker 17): its
    cells come out grey, part ink and part plate, and it is refused here.
    """
    size = _CELLS * _CELL_PX
    target = np.array([[0, 0], [size, 0], [size, size], [0, size]], dtype=np.float32)
    warp = cv2.getPerspectiveTransform(points.astype(np.float32), target)
    square = cv2.warpPerspective(grey, warp, (size, size), flags=cv2.INTER_LINEAR).astype(np.float32)
    inner = square.reshape(_CELLS, _CELL_PX, _CELLS, _CELL_PX)[:, 2:-2, :, 2:-2]
    means = inner.mean(axis=(1, 3))
    border = np.concatenate([means[0], means[-1], means[1:-1, 0], means[1:-1, -1]])
    black = float(np.median(border))
    white = float(np.percentile(inner[1:-1, :, 1:-1, :], 95))  # the brightest ink-free paper of the bits
    contrast = white - black
    if contrast < _MIN_CONTRAST:
        return False
    level = (means - black) / contrast
    return bool(np.all(np.minimum(level, 1 - level) <= _MAX_GREY_CELL))


def _pose(marker_id: int, points: np.ndarray, square: np.ndarray, matrix: np.ndarray, dist: np.ndarray
          ) -> MarkerSighting | None:
    count, rvecs, tvecs, errors = cv2.solvePnPGeneric(square, points, matrix, dist,
                                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if count == 0:
        return None
    yaws = [_yaw(rvec) for rvec in rvecs]
    error = float(np.asarray(errors).ravel()[0])
    if not math.isfinite(error) or error > MAX_REPROJECTION_PX:
        return None
    x, _y, z = np.asarray(tvecs[0]).ravel().tolist()
    if z <= 0:
        return None
    return MarkerSighting(
        marker_id=marker_id,
        corners=tuple((float(u), float(v)) for u, v in points),
        range_m=math.hypot(x, z),
        bearing_deg=math.degrees(math.atan2(x, z)),
        yaw_deg=yaws[0],
        other_yaw_deg=yaws[-1],
        reprojection_px=error,
    )


def _yaw(rvec: np.ndarray) -> float:
    """The marker's turn (degrees, see the module's docstring) from its rotation: where its face points."""
    rotation, _ = cv2.Rodrigues(rvec)
    nx, nz = rotation[0, 2], rotation[2, 2]
    return math.degrees(math.remainder(math.atan2(nx, nz) - math.pi, math.tau))
