"""Frames from a camera on the brain's computer: a device number, a video file or a folder of images.

`open_source("0")` is the first camera (cv2.VideoCapture(0)); a file is a video OpenCV can read;
a folder yields its images (PNG, JPEG, BMP, TIFF) in name order. Each frame is a BGR image.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


class SourceError(ValueError):
    """A frame source that cannot be opened: the message says which and why."""


def open_source(device: str) -> Iterator[np.ndarray]:
    """The frames of `device` (a camera number, a video file, or a folder of images), checked first."""
    path = Path(device)
    if device.isdigit():
        return _capture(cv2.VideoCapture(int(device)), f"camera {device}")
    if path.is_dir():
        images = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not images:
            raise SourceError(f"{device}: no images in this folder ({', '.join(IMAGE_SUFFIXES)})")
        return _images(images)
    if path.is_file():
        return _capture(cv2.VideoCapture(str(path)), str(path))
    raise SourceError(f"--device {device}: no such camera number, video file or folder")


def read_image(path: Path) -> np.ndarray:
    """One image file as BGR; SourceError if it is missing or OpenCV cannot read it."""
    if not path.is_file():
        raise SourceError(f"{path}: no such file: give the photos' paths")
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise SourceError(f"{path}: not an image OpenCV can read ({', '.join(IMAGE_SUFFIXES)})")
    return image


def _images(paths: list[Path]) -> Iterator[np.ndarray]:
    for path in paths:
        yield read_image(path)


def _capture(capture: cv2.VideoCapture, name: str) -> Iterator[np.ndarray]:
    if not capture.isOpened():
        raise SourceError(f"{name}: cannot be opened (no such camera, or a video format OpenCV cannot read)")
    return _frames(capture)


def _frames(capture: cv2.VideoCapture) -> Iterator[np.ndarray]:
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                return
            yield frame
    finally:
        capture.release()
