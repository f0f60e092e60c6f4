"""What the robot's camera sees: ArUco markers in real frames, by OpenCV's own detector (SPEC §3).

A core without I/O: images (numpy arrays) and values in, `MarkerSighting`s out.

- `camera`: `CameraModel`, the pinhole (and distortion) a frame was taken with; TOML calibration files;
- `aruco`: `detect(image, camera, marker_side_m)`, every DICT_4X4_250 marker with its pose;
- `sighting`: what a sighting hands the brain (the `Detection` GET /aruco builds) and what the
  web answers about it;
- `frames`: image bytes (JPEG/PNG) checked and decoded, with the limits POST /camera/frame keeps;
- `render`: frames of markers at known poses, for tests and the simulator.
"""


from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {"CameraError": "camera", "CameraModel": "camera", "load_camera": "camera",
            "MarkerSighting": "aruco", "detect": "aruco", "to_detections": "sighting"}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    """The exports load OpenCV only when first used (`rdbot --help` imports the CLI modules, not cv2)."""
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"rdbot.vision.{_EXPORTS[name]}"), name)
