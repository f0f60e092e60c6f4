"""The camera's pictures for a recording: frames as JPEG `CompressedImage`s, the markers found in
them as `ImageAnnotations`, at a bounded rate.

When the vision path runs on pictures, at most one frame per `image_s` of log time is recorded,
with its sightings, the encoding handed to the recorder's `defer`:

- `CameraTap.poll`: the simulator renders each frame and `rdbot.vision.detect` reads it
  (`--camera frames`); the camera's newest frame is encoded as JPEG.
- `PostedTap.take`: a phone (or `rdbot camera`) posts JPEG or PNG frames to POST /camera/frame,
  which `detect` reads (the brain service's `frame` seam); the bytes are recorded as received.
  The camera channels appear with the first such frame.

Both messages are in the `camera` frame (the lens: x right, y down, z forward), which `/tf`
places on `base_link`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from foxglove import messages as fm

from rdbot.record.picture import CAMERA, stamp
from rdbot.record.topics import Channels
from rdbot.sim.frames import LENS_HEIGHT_M

JPEG_QUALITY = 80
_OUTLINE = fm.Color(r=0.1, g=0.9, b=0.2, a=1.0)
_LABEL = fm.Color(r=1.0, g=1.0, b=1.0, a=1.0)
_LABEL_BACK = fm.Color(r=0.0, g=0.0, b=0.0, a=0.6)
LENS_M = LENS_HEIGHT_M  # where the lens is on the robot: `camera` is that high above base_link


def image(ns: int, frame: Any, quality: int = JPEG_QUALITY) -> fm.CompressedImage:
    """A grey or BGR frame as a JPEG picture in the camera frame."""
    import cv2

    ok, jpeg = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError(f"OpenCV could not encode a {frame.shape} frame as JPEG")
    return fm.CompressedImage(timestamp=stamp(ns), frame_id=CAMERA, data=jpeg.tobytes(), format="jpeg")


def annotations(ns: int, sightings: Sequence[Any]) -> fm.ImageAnnotations:
    """Each sighted marker's outline (its four corners, a closed line) and its id, in pixels."""
    outlines, labels = [], []
    for s in sightings:
        corners = [fm.Point2(x=float(x), y=float(y)) for x, y in s.corners]
        outlines.append(fm.PointsAnnotation(timestamp=stamp(ns), type=fm.PointsAnnotationType.LineLoop,
                                            points=corners, outline_color=_OUTLINE, thickness=2.0))
        top = min(s.corners, key=lambda c: c[1])
        labels.append(fm.TextAnnotation(timestamp=stamp(ns), position=fm.Point2(x=float(top[0]),
                                                                                  y=float(top[1]) - 6.0),
                                        text=f"{s.marker_id}  {s.range_m:.2f} m", font_size=14.0,
                                        text_color=_LABEL, background_color=_LABEL_BACK))
    return fm.ImageAnnotations(points=outlines, texts=labels)


class _Pictures:
    """What both taps share: the channels, the rate, and writing one picture with its outlines."""

    def __init__(self, channels: Channels, defer: Callable[..., None], image_s: float) -> None:
        if not image_s > 0:
            raise ValueError(f"image_s must be above 0 seconds, got {image_s}")
        self._ch = channels
        self._defer = defer
        self.image_ns = round(image_s * 1e9)  # the shortest time between two pictures
        self.next_ns = 0  # log time of the next picture due

    def _log(self, ns: int, picture: fm.CompressedImage, sightings: Sequence[Any]) -> None:
        self._ch.camera_image.log(picture, log_time=ns)
        self._ch.camera_annotations.log(annotations(ns, sightings), log_time=ns)


class CameraTap(_Pictures):
    """Takes a frame camera's newest picture (its `last_frame` and `last_sightings`) for the recording."""

    def __init__(self, camera: Any, channels: Channels, defer: Callable[..., None], image_s: float) -> None:
        super().__init__(channels, defer, image_s)
        self._camera = camera
        self._taken: Any = None

    def poll(self, ns: int) -> None:
        """Take the newest frame if it is new and a picture is due (the caller checks `next_ns`)."""
        frame = self._camera.last_frame
        if frame is None or frame is self._taken:
            return
        self._taken = frame
        self.next_ns = ns + self.image_ns
        self._defer(self._write, ns, frame, list(self._camera.last_sightings))

    def _write(self, ns: int, frame: Any, sightings: list[Any]) -> None:
        self._log(ns, image(ns, frame), sightings)


class PostedTap(_Pictures):
    """Takes the frames posted to the brain (its service's `frame` seam), their bytes as received."""

    def take(self, ns: int, picture: bytes, kind: str, sightings: Sequence[Any]) -> None:
        """Record this frame ("JPEG" or "PNG") and its sightings if a picture is due at `ns`; else drop it."""
        if ns < self.next_ns:
            return
        self.next_ns = ns + self.image_ns
        self._ch.add_camera()
        self._defer(self._write, ns, bytes(picture), kind.lower(), list(sightings))

    def _write(self, ns: int, picture: bytes, kind: str, sightings: list[Any]) -> None:
        self._log(ns, fm.CompressedImage(timestamp=stamp(ns), frame_id=CAMERA, data=picture, format=kind),
                  sightings)
