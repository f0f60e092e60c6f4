"""The simulated phone camera that takes pictures: frames rendered from the robot's pose and read by
`rdbot.vision.detect`, as the real phone's are, instead of the geometric shortcut of `Camera`.

A frame is a pinhole picture (640 × 480, the camera's field of view) of the floor plan seen from
the lens: per column of the image, a ray cast to the nearest wall, obstacle or person gives a plain
wall band (shaded with distance) between a lighter ceiling and a darker floor; the site's printed
markers in sight are painted on it at their true size; then the light changes, the image blurs
and gets sensor noise, all drawn from the camera's seeded noise stream. What `detect` finds in it
goes to the brain as the `Detection`s the web would send (`rdbot.vision.sighting`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from rdbot.geometry import Detection
from rdbot.sim.floor import Floor
from rdbot.sim.noise import NoiseStream
from rdbot.sim.sensors import Camera, CameraParams, MarkerLike
from rdbot.vision.aruco import MarkerSighting, detect
from rdbot.vision.camera import CameraModel
from rdbot.vision.render import QUIET_ZONE, Look, marker_texture, render_planes, wall_marker
from rdbot.vision.sighting import to_detections

FRAME_SIZE = (640, 480)
LENS_HEIGHT_M = 1.0  # the phone on the robot, level with the markers' centres
CEILING_M = 2.6
_COLUMNS = 160  # rays cast per frame, one per 4 pixel columns
_MAX_DEPTH_M = 20.0


class FrameCamera(Camera):
    """`Camera` that renders each frame and detects the markers in it (see the module docstring)."""

    __slots__ = ("model", "_pixels", "_textures", "last_frame", "last_sightings")

    def __init__(self, params: CameraParams, markers: Iterable[MarkerLike], noise: NoiseStream) -> None:
        super().__init__(params, markers, noise)
        self.model = CameraModel.pinhole(*FRAME_SIZE, hfov_deg=params.fov_deg)
        self._pixels = np.random.default_rng(int(noise.uniform() * 2**32))  # the sensor's pixel noise
        self._textures = {marker_id: marker_texture(marker_id) for marker_id in self._ids}
        self.last_frame: np.ndarray | None = None  # the newest frame and what `detect` found in it
        self.last_sightings: list[MarkerSighting] = []

    @property
    def reach_m(self) -> float:
        """How far the rendered frame's rays go: people nearer than this show in it."""
        return _MAX_DEPTH_M

    def see(self, floor: Floor, x: float, y: float, theta: float, people: np.ndarray) -> list[Detection]:
        """The registry markers `detect` finds in the frame taken from (x, y, θ), nearest first."""
        sight = self.in_sight(floor, x, y, theta, people)
        self.last_frame = frame = self.render(floor, x, y, theta, people, [k for k, _, _ in sight])
        self.last_sightings = sightings = detect(frame, self.model, self.params.marker_side_m)
        applied, _unknown = to_detections(sightings, self._ids)
        seen = [detection for _, detection in applied]
        self.stats.record({self._ids[k]: (r, b) for k, r, b in sight}, seen)
        return seen

    def render(self, floor: Floor, x: float, y: float, theta: float, people: np.ndarray,
               markers: list[int]) -> np.ndarray:
        """The grey frame from (x, y, θ) showing the markers of index `markers` (those in sight)."""
        side = self.params.marker_side_m
        planes = []
        for k in markers:
            facing = self._facing[k]
            if facing is None:
                continue
            square = wall_marker(x, y, theta, *self._xy[k], facing, side)
            centre = square.mean(axis=0)
            planes.append((self._textures[self._ids[k]], centre + (square - centre) * (1 + 2 * QUIET_ZONE)))
        planes.sort(key=lambda plane: -float(plane[1][:, 2].mean()))  # far first: near ones cover them
        u = self._noise.uniform
        look = Look(gain=0.75 + 0.4 * u(), offset=20 * u() - 10, gradient=0.2 * u(), blur_px=0.3 + 0.7 * u(),
                    noise=1 + 3 * u())
        return render_planes(self.model, planes, self._scene(floor, x, y, theta, people), look, self._pixels)

    def _scene(self, floor: Floor, x: float, y: float, theta: float, people: np.ndarray) -> np.ndarray:
        """Walls, floor and ceiling as plain surfaces: one cast ray per few columns gives the depth."""
        model = self.model
        width, height = FRAME_SIZE
        columns = (np.arange(_COLUMNS) + 0.5) * (width / _COLUMNS)
        angles = np.arctan((columns - model.cx) / model.fx)
        count = len(angles)
        reach = floor.cast_many(np.full(count, x), np.full(count, y), theta + angles, _MAX_DEPTH_M, people)
        depth = np.maximum(reach * np.cos(angles), 0.05)
        bottom = model.cy + model.fy * LENS_HEIGHT_M / depth
        top = model.cy - model.fy * (CEILING_M - LENS_HEIGHT_M) / depth
        rows = np.arange(height)[:, None] + 0.5
        wall_shade = np.clip(215 - 9 * reach, 110, 215)
        floor_shade = 95 + 40 * (rows - model.cy) / height
        scene = np.where(rows < top, 235.0, np.where(rows > bottom, floor_shade, wall_shade))
        return np.clip(np.repeat(scene, width // _COLUMNS, axis=1), 0, 255).astype(np.uint8)

