"""What the robot's camera sees: ArUco markers in real frames, by OpenCV's own detector (SPEC §3).

A core without I/O: images (numpy arrays) and values in, `MarkerSighting`s out.

- `camera`: `CameraModel`, the pinhole (and distortion) a frame was taken with; TOML calibration files;
- `detect`: `detect(image, camera, marker_side_m)`, every DICT_4X4_250 marker with its pose;
- `sighting`: what a sighting hands the brain (the `Detection` GET /aruco builds) and what the
  web answers about it;
- `frames`: image bytes (JPEG/PNG) checked and decoded, with the limits POST /camera/frame keeps;
- `render`: frames of markers at known poses, for tests and the simulator.
"""

from rdbot.vision.camera import CameraError, CameraModel, load_camera
from rdbot.vision.detect import MarkerSighting, detect
from rdbot.vision.sighting import to_detections

__all__ = ["CameraError", "CameraModel", "MarkerSighting", "detect", "load_camera", "to_detections"]
