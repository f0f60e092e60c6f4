"""What sightings hand the brain: the `Detection` GET /aruco builds, for the markers of the registry.

One place for both the web (POST /camera/frame) and the simulator's frame camera: markers not in
the site's registry are reported (as `unknown`) and ignored.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable
from typing import TYPE_CHECKING, Any

from rdbot.geometry import Detection

if TYPE_CHECKING:  # OpenCV loads with the detector, not with the web app that imports this
    from rdbot.vision.aruco import MarkerSighting


def to_detection(sighting: MarkerSighting) -> Detection:
    """The detection GET /aruco would build from the same id, range, bearing and yaw."""
    s = sighting
    return Detection.from_degrees(s.marker_id, s.range_m, s.bearing_deg, s.yaw_deg)


def to_detections(
    sightings: Iterable[MarkerSighting], known: Collection[int]
) -> tuple[list[tuple[MarkerSighting, Detection]], list[MarkerSighting]]:
    """(each sighting of a registry marker with its detection, the sightings of unknown ids)."""
    applied, unknown = [], []
    for sighting in sightings:
        if sighting.marker_id in known:
            applied.append((sighting, to_detection(sighting)))
        else:
            unknown.append(sighting)
    return applied, unknown


def sighting_json(sighting: MarkerSighting, applied: bool) -> dict[str, Any]:
    """A sighting as POST /camera/frame answers it: the very numbers the brain was given (GET /aruco
    with them does the same), the corners to a tenth of a pixel for drawing."""
    return {
        "id": sighting.marker_id,
        "range_m": sighting.range_m,
        "bearing_deg": sighting.bearing_deg,
        "yaw_deg": sighting.yaw_deg,
        "reprojection_px": round(sighting.reprojection_px, 3),
        "corners": [[round(u, 1), round(v, 1)] for u, v in sighting.corners],
        "applied": applied,
    }
