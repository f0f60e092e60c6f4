"""The camera a frame was taken with: image size, focal lengths, principal point and distortion.

A calibration file (written by `rdbot camera calibrate`) is TOML:

    [camera]
    width = 640          # the size of the calibration photos, pixels
    height = 480
    fx = 554.3           # focal lengths, pixels
    fy = 554.3
    cx = 320.0           # principal point, pixels
    cy = 240.0
    distortion = [0.0, 0.0, 0.0, 0.0, 0.0]   # OpenCV's k1, k2, p1, p2, k3
    rms_px = 0.31        # optional: the calibration's RMS reprojection error

With no file, the camera is a pinhole with a 60° horizontal field of view, the principal point at
the image centre and no distortion (as the simulator's camera). A model is used on frames of any
size with the same shape: it scales with the frame (a phone sends 640 px wide frames).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEFAULT_HFOV_DEG = 60.0
_SHAPE_TOLERANCE = 0.01


class CameraError(ValueError):
    """A calibration file or model refused: the message names the field and what was expected."""


@dataclass(frozen=True, slots=True)
class CameraModel:
    """A calibrated (or default) camera at the image size `width` × `height` pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    rms_px: float | None = None

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= 16384:
                raise CameraError(f"camera {name}: expected whole pixels from 16 to 16384, got {value!r}")
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not _finite(value) or value <= 0:
                raise CameraError(f"camera {name}: expected a focal length above 0 pixels, got {value!r}")
        for name, size in (("cx", self.width), ("cy", self.height)):
            value = getattr(self, name)
            if not _finite(value) or not 0 <= value <= size:
                raise CameraError(f"camera {name}: expected a principal point inside the image "
                                  f"(0 to {size} pixels), got {value!r}")
        if len(self.distortion) not in (4, 5, 8, 12, 14) or not all(map(_finite, self.distortion)):
            raise CameraError(f"camera distortion: expected 4, 5, 8, 12 or 14 numbers (OpenCV's k1, k2, "
                              f"p1, p2[, k3...]), got {list(self.distortion)!r}")

    @classmethod
    def pinhole(cls, width: int, height: int, hfov_deg: float = DEFAULT_HFOV_DEG) -> CameraModel:
        """The default camera: `hfov_deg` across the width, square pixels, centred, no distortion."""
        if not _finite(hfov_deg) or not 1 <= hfov_deg <= 170:
            raise CameraError(f"camera hfov_deg: expected 1 to 170 degrees, got {hfov_deg!r}")
        focal = (width / 2) / math.tan(math.radians(hfov_deg) / 2)
        return cls(width, height, focal, focal, width / 2, height / 2)

    @property
    def hfov_deg(self) -> float:
        """The horizontal field of view, degrees (from fx and the width)."""
        return math.degrees(2 * math.atan2(self.width / 2, self.fx))

    def matrix(self) -> np.ndarray:
        """OpenCV's 3×3 camera matrix."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], dtype=np.float64)

    def dist_coeffs(self) -> np.ndarray:
        """OpenCV's distortion vector."""
        return np.array(self.distortion, dtype=np.float64)

    def at_size(self, width: int, height: int) -> CameraModel:
        """This camera for frames of `width` × `height` (the same shape, scaled); CameraError otherwise."""
        if (width, height) == (self.width, self.height):
            return self
        if abs(width * self.height / (height * self.width) - 1) > _SHAPE_TOLERANCE:
            raise CameraError(
                f"frame {width}×{height} has another shape than the camera's calibration "
                f"{self.width}×{self.height}: send frames of that shape, or calibrate at this size"
            )
        sx, sy = width / self.width, height / self.height
        return CameraModel(width, height, self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy,
                           self.distortion, self.rms_px)

    def to_toml(self) -> str:
        """The calibration file's text (see the module's docstring)."""
        lines = ["# rdbot camera calibration (read by --camera-file)", "[camera]",
                 f"width = {self.width}", f"height = {self.height}"]
        lines += [f"{name} = {getattr(self, name)!r}" for name in ("fx", "fy", "cx", "cy")]
        lines.append(f"distortion = [{', '.join(repr(float(d)) for d in self.distortion)}]")
        if self.rms_px is not None:
            lines.append(f"rms_px = {self.rms_px!r}")
        return "\n".join(lines) + "\n"


def load_camera(path: str | Path) -> CameraModel:
    """The camera described by the calibration file at `path`; CameraError naming the file and field."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CameraError(f"{path}: cannot read the camera file ({exc.strerror or exc})") from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CameraError(f"{path}: not a TOML file ({exc})") from exc
    table = doc.get("camera")
    if not isinstance(table, dict):
        raise CameraError(f"{path}: expected a [camera] table (width, height, fx, fy, cx, cy, distortion)")
    allowed = ("width", "height", "fx", "fy", "cx", "cy", "distortion", "rms_px")
    unknown = [key for key in table if key not in allowed]
    missing = [key for key in allowed[:6] if key not in table]
    if unknown or missing:
        what = f"unknown key {unknown[0]!r}" if unknown else f"missing {', '.join(missing)}"
        raise CameraError(f"{path}: camera: {what}; expected {', '.join(allowed)}")
    distortion = table.get("distortion", [0.0] * 5)
    if not isinstance(distortion, list):
        raise CameraError(f"{path}: camera distortion: expected a list of numbers, got {distortion!r}")
    try:
        return CameraModel(table["width"], table["height"], table["fx"], table["fy"], table["cx"],
                           table["cy"], tuple(distortion), table.get("rms_px"))
    except CameraError as exc:
        raise CameraError(f"{path}: {exc}") from exc


def _finite(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
