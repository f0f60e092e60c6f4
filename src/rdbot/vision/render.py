"""Frames of printed markers seen at known poses: a pinhole projection, then lighting, blur and noise.

For the tests (accuracy against the truth), the benchmark and the simulator's camera. A marker is
placed by what the detector reports (`Placement`: range, bearing, yaw, in the conventions of
`rdbot.geometry.Detection`), so a rendered frame's truth is the very numbers `detect` should find.
The scene is rendered at twice the size and averaged down, so small far markers are not aliased.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from rdbot.vision.aruco import DICTIONARY
from rdbot.vision.camera import CameraModel

QUIET_ZONE = 0.25
"""The white paper around a printed marker's black square, as a fraction of the square's side."""
_SUPERSAMPLE = 2
_CELL_PX = 24  # texture pixels per marker cell (6 cells across: 4 bits and the black border)


@dataclass(frozen=True, slots=True)
class Placement:
    """A marker in front of the camera: centre at `range_m` (in the floor plane) and `bearing_deg`
    (clockwise from the optical axis), turned by `yaw_deg` (0 facing the camera, clockwise), its
    centre `height_m` above the lens (negative: below)."""

    marker_id: int
    range_m: float
    bearing_deg: float = 0.0
    yaw_deg: float = 0.0
    height_m: float = 0.0

    def corners(self, side_m: float) -> np.ndarray:
        """The printed square's corners (top-left, top-right, bottom-right, bottom-left) in the camera
        frame (x right, y down, z forward), metres."""
        b, phi = math.radians(self.bearing_deg), math.radians(self.yaw_deg) + math.pi
        centre = np.array([self.range_m * math.sin(b), -self.height_m, self.range_m * math.cos(b)])
        normal = np.array([math.sin(phi), 0.0, math.cos(phi)])  # out of the marker's face
        right, up = np.array([-normal[2], 0.0, normal[0]]), np.array([0.0, -1.0, 0.0])
        half = side_m / 2
        signs = ((-1, 1), (1, 1), (1, -1), (-1, -1))
        return np.array([centre + half * (sx * right + sy * up) for sx, sy in signs])


@dataclass(frozen=True, slots=True)
class Look:
    """How the frame is spoiled: brightness gain and offset, a left-right light gradient, Gaussian
    blur (sigma, pixels) and sensor noise (sigma, grey levels)."""

    gain: float = 1.0
    offset: float = 0.0
    gradient: float = 0.0
    blur_px: float = 0.0
    noise: float = 0.0


def wall_marker(camera_x: float, camera_y: float, heading: float, x: float, y: float, facing: float,
                side_m: float, height_m: float = 0.0) -> np.ndarray:
    """The square's corners (TL, TR, BR, BL as printed; 4×3, camera frame) of a marker on a map wall
    at (x, y) facing `facing` (radians, the map's θ), its centre `height_m` above the lens, seen by a
    level camera at (camera_x, camera_y) looking along `heading`."""
    right = np.array([math.sin(facing), -math.cos(facing)])  # the viewer's right, facing the marker
    half = side_m / 2
    corners = []
    for sx, up in ((-1, 1), (1, 1), (1, -1), (-1, -1)):
        px, py = np.array([x, y]) + sx * half * right
        dx, dy = px - camera_x, py - camera_y
        forward = dx * math.cos(heading) + dy * math.sin(heading)
        rightward = -dx * math.sin(heading) + dy * math.cos(heading)
        corners.append((rightward, -(height_m + up * half), forward))
    return np.array(corners)


def marker_texture(marker_id: int) -> np.ndarray:
    """The printed marker as a grey image: the black square with its white quiet zone around it."""
    side = 6 * _CELL_PX
    square = cv2.aruco.generateImageMarker(DICTIONARY, marker_id, side, borderBits=1)
    pad = round(QUIET_ZONE * side)
    return cv2.copyMakeBorder(square, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)


def project(camera: CameraModel, points: np.ndarray) -> np.ndarray:
    """Pixel positions (N×2) of camera-frame points (N×3, z > 0), distortion included."""
    pixels, _ = cv2.projectPoints(points.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), camera.matrix(),
                                  camera.dist_coeffs())
    return pixels.reshape(-1, 2)


def backdrop(camera: CameraModel, horizon: float = 0.55, wall: int = 190, floor: int = 120) -> np.ndarray:
    """A plain grey scene: a wall above `horizon` (fraction of the height), a darker floor below."""
    image = np.full((camera.height, camera.width), wall, dtype=np.uint8)
    image[round(horizon * camera.height):] = floor
    return image


def render(
    camera: CameraModel, placements: Sequence[Placement], side_m: float, background: np.ndarray | None = None,
    look: Look = Look(), rng: np.random.Generator | None = None,
) -> np.ndarray:
    """A grey frame (uint8, camera.height × camera.width) showing each marker on `background`."""
    markers = [(p.marker_id, p.corners(side_m)) for p in placements]
    return render_corners(camera, markers, background, look, rng)


def render_corners(
    camera: CameraModel, markers: Sequence[tuple[int, np.ndarray]], background: np.ndarray | None = None,
    look: Look = Look(), rng: np.random.Generator | None = None,
) -> np.ndarray:
    """As `render`, each marker given by its id and its square's corners in the camera frame (4×3, m)."""
    planes = []
    for marker_id, square in sorted(markers, key=lambda m: -float(np.linalg.norm(m[1].mean(axis=0)))):
        centre = square.mean(axis=0)  # far ones first: near ones cover them
        planes.append((marker_texture(marker_id), centre + (square - centre) * (1 + 2 * QUIET_ZONE)))
    return render_planes(camera, planes, background, look, rng)


def render_planes(
    camera: CameraModel, planes: Sequence[tuple[np.ndarray, np.ndarray]],
    background: np.ndarray | None = None, look: Look = Look(), rng: np.random.Generator | None = None,
) -> np.ndarray:
    """A grey frame of flat pictures (grey texture, its corners TL, TR, BR, BL in the camera frame),
    painted in order over `background` (default: `backdrop`), then spoiled by `look`."""
    k = _SUPERSAMPLE
    big = CameraModel(camera.width * k, camera.height * k, camera.fx * k, camera.fy * k,
                      (camera.cx + 0.5) * k - 0.5, (camera.cy + 0.5) * k - 0.5, camera.distortion)
    back = backdrop(camera) if background is None else background
    scene = cv2.resize(back, (big.width, big.height), interpolation=cv2.INTER_LINEAR).astype(np.float32)
    for texture, corners in planes:
        paint_plane(scene, big, texture, corners)
    frame = cv2.resize(scene, (camera.width, camera.height), interpolation=cv2.INTER_AREA)
    return _spoil(frame, look, rng or np.random.default_rng(0))


def paint_plane(scene: np.ndarray, camera: CameraModel, texture: np.ndarray, corners: np.ndarray) -> None:
    """Paint a flat picture (grey `texture`) onto `scene` (float32, the camera's size) where its
    corners (TL, TR, BR, BL; 4×3, camera frame, metres) project; nothing if any is behind the lens."""
    if np.any(corners[:, 2] <= 0.05):
        return
    texture = texture.astype(np.float32)
    height, width = texture.shape
    source = np.array([[0, 0], [width, 0], [width, height], [0, height]], dtype=np.float32) - 0.5
    target = project(camera, corners).astype(np.float32)
    if not np.isfinite(target).all() or np.abs(target).max() > 1e5:
        return
    left, top = np.maximum(np.floor(target.min(axis=0)).astype(int) - 1, 0)
    right = min(int(np.ceil(target[:, 0].max())) + 2, scene.shape[1])
    bottom = min(int(np.ceil(target[:, 1].max())) + 2, scene.shape[0])
    if right <= left or bottom <= top:
        return  # outside the frame
    homography = cv2.getPerspectiveTransform(source, target - np.array([left, top], dtype=np.float32))
    shape = (right - left, bottom - top)  # only the picture's box is warped
    warped = cv2.warpPerspective(texture, homography, shape, flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(np.ones_like(texture), homography, shape, flags=cv2.INTER_LINEAR)
    region = scene[top:bottom, left:right]
    region *= 1 - mask
    region += warped * mask


def _spoil(frame: np.ndarray, look: Look, rng: np.random.Generator) -> np.ndarray:
    out = frame * look.gain + look.offset
    if look.gradient:
        out *= np.linspace(1 - look.gradient, 1 + look.gradient, frame.shape[1], dtype=np.float32)
    if look.blur_px > 0:
        out = cv2.GaussianBlur(out, (0, 0), look.blur_px)
    if look.noise > 0:
        out = out + rng.normal(0, look.noise, out.shape).astype(np.float32)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)
