"""`rdbot camera`'s loop: frames at a chosen rate, each through `detect` here or POSTed to a brain.

Without a brain URL the sightings are only printed (checked against the site's registry); with
one, each frame goes to POST /camera/frame as the phone page sends it, and the brain's answer
(applied or not) is printed.
"""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from rdbot.sites import Site
from rdbot.vision.aruco import detect
from rdbot.vision.camera import CameraModel
from rdbot.vision.frames import encode_frame
from rdbot.vision.sighting import sighting_json

_WIDTH = 640  # frames are sent as the phone page sends them


class FeedError(RuntimeError):
    """The brain cannot be reached or refuses the camera: one sentence saying what to do."""


class Feed:
    """Sightings of one camera for one site, looked at here or by the brain at `brain_url`."""

    def __init__(self, site: Site, camera: CameraModel | None, brain_url: str | None, token: str | None,
                 timeout_s: float = 5.0) -> None:
        self._site, self._camera, self._token, self._timeout = site, camera, token, timeout_s
        self._url = None if brain_url is None else brain_url.rstrip("/") + "/camera/frame"
        self.sighted = 0

    def run(self, frames: Iterable[np.ndarray], rate_hz: float, limit: int | None,
            say: Callable[[str], Any]) -> int:
        """Look at up to `limit` frames, at most `rate_hz` a second; say a line per frame with markers."""
        period, due, count = 1.0 / rate_hz, time.monotonic(), 0
        for frame in frames:
            if limit is not None and count >= limit:
                break
            markers = self.look(frame)
            if markers:
                self.sighted += 1
                say(f"frame {count}: " + "; ".join(_describe(m) for m in markers))
            count += 1
            due += period
            time.sleep(max(0.0, due - time.monotonic()))
        return count

    def look(self, frame: np.ndarray) -> list[dict[str, Any]]:
        """The markers of one frame, as POST /camera/frame answers them."""
        if self._url is None:
            sightings = detect(frame, self._camera, self._site.marker_side_m)
            return [sighting_json(s, applied=False) | {"known": s.marker_id in self._site.markers}
                    for s in sightings]
        height, width = frame.shape[:2]
        if width > _WIDTH:
            import cv2

            frame = cv2.resize(frame, (_WIDTH, round(height * _WIDTH / width)), interpolation=cv2.INTER_AREA)
        return self._post(encode_frame(frame))["markers"]

    def _post(self, body: bytes) -> dict[str, Any]:
        assert self._url is not None
        headers = {"Content-Type": "image/jpeg"}
        if self._token:
            headers["Authorization"] = f"Bearer {self._token}"
        request = urllib.request.Request(self._url, data=body, headers=headers, method="POST")
        try:
            with urllib.request.urlopen(request, timeout=self._timeout) as response:
                return json.loads(response.read())
        except urllib.error.HTTPError as exc:
            try:
                why = json.loads(exc.read()).get("msg", exc.reason)
            except (json.JSONDecodeError, AttributeError):
                why = exc.reason
            raise FeedError(f"{self._url}: {exc.code} {why}") from None
        except (urllib.error.URLError, OSError) as exc:
            reason = getattr(exc, "reason", exc)
            raise FeedError(f"{self._url}: cannot reach the brain ({reason}); is it running?") from None


def _describe(marker: dict[str, Any]) -> str:
    verdict = "applied" if marker["applied"] else (
        "in the registry" if marker.get("known") else "not in the site's registry")
    return (f"#{marker['id']} {marker['range_m']:.2f} m, bearing {marker['bearing_deg']:+.1f}°, "
            f"yaw {marker['yaw_deg']:+.1f}° ({marker['reprojection_px']:.2f} px; {verdict})")
