"""The phone camera's routes: GET /camera (the page) and POST /camera/frame (a frame to look at).

A frame goes through `rdbot.vision.detect`, and each sighting of a registry marker reaches the
brain as the very `Detection` GET /aruco builds (`rdbot.vision.sighting`), through the same
`RobotService.detection`; markers not in the registry are answered with `applied: false`. The
frame as received and its sightings then go to `RobotService.frame` (a recorder's seam).
Who may call them is the app's business: it hands in `authorise`, its GET /aruco check (staff
session, or the camera token; the same rate limit), which raises the app's own errors.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Query
from fastapi import Request as HttpRequest
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, JSONResponse

from rdbot.vision.camera import CameraError, CameraModel
from rdbot.vision.frames import MAX_BYTES, FrameError, decode_frame, media_kind
from rdbot.vision.sighting import sighting_json, to_detections
from rdbot.vocab import Actor
from rdbot.web.service import RobotService

Authorise = Callable[[HttpRequest, str | None], Actor]
"""(request, token from ?token= or Bearer, else None) -> the caller; raises the app's 401/403/429."""

_MB = MAX_BYTES // (1024 * 1024)
_PAGE = Path(__file__).parent / "static" / "camera.html"
_FRAME_BODY = {"requestBody": {"required": True, "content": {
    "image/jpeg": {"schema": {"type": "string", "format": "binary"}},
    "image/png": {"schema": {"type": "string", "format": "binary"}},
}}}


def camera_routes(authorise: Authorise, service: RobotService, camera: CameraModel | None) -> APIRouter:
    """The router of GET /camera and POST /camera/frame; `camera` None is the default 60° pinhole."""
    router = APIRouter(tags=["camera"])
    known = frozenset(m.id for m in service.site_map.markers)
    side = service.site_map.marker_side_m

    @router.get("/camera", include_in_schema=False)
    async def page(request: HttpRequest, token: str | None = None) -> FileResponse:
        authorise(request, token)
        return FileResponse(_PAGE, headers={"Cache-Control": "no-cache"})

    @router.post("/camera/frame", openapi_extra=_FRAME_BODY, max_body_size=MAX_BYTES, responses={
        code: {"model": None, "description": why} for code, why in (
            (400, "empty, damaged or truncated image"), (401, "no staff session and no camera token"),
            (413, f"over {_MB} MB or 4096 px a side"), (415, "not JPEG or PNG"),
            (429, "too many bad tokens"))})
    async def frame(
        request: HttpRequest,
        token: Annotated[str | None, Query(description="the camera token (or send it as Bearer)")] = None,
    ) -> Any:
        """A camera frame (JPEG or PNG body): the markers in it, each applied to the pose if in the registry.

        Answer: `{"ok": true, "markers": [{"id", "range_m", "bearing_deg", "yaw_deg", "reprojection_px",
        "corners", "applied"}], "size": [width, height], "ms": server time}`; range in metres, angles
        in degrees as GET /aruco takes them, corners in pixels of the frame sent.
        """
        started = time.perf_counter()
        authorise(request, token or _bearer(request))
        try:
            kind = media_kind(request.headers.get("content-type"))
            body = await _read_body(request)
            grey = await run_in_threadpool(decode_frame, body, kind)
            from rdbot.vision.aruco import detect  # OpenCV loads with the first frame, not at start-up

            sightings = await run_in_threadpool(detect, grey, camera, side)
        except FrameError as exc:
            return JSONResponse({"ok": False, "msg": exc.msg}, status_code=exc.status)
        except CameraError as exc:
            return JSONResponse({"ok": False, "msg": str(exc)}, status_code=400)
        applied, unknown = to_detections(sightings, known)
        answers = []
        for sighting, detection in applied:
            result = await service.detection(detection)
            answers.append(sighting_json(sighting, result.ok))
        answers += [sighting_json(s, False) for s in unknown]
        service.frame(body, kind, sightings)  # for whoever watches the camera (a recording)
        answers.sort(key=lambda a: a["range_m"])
        return {"ok": True, "markers": answers, "size": [grey.shape[1], grey.shape[0]],
                "ms": round((time.perf_counter() - started) * 1000, 2)}

    return router


def _bearer(request: HttpRequest) -> str | None:
    header = request.headers.get("authorization", "")
    return header[7:].strip() or None if header.lower().startswith("bearer ") else None


async def _read_body(request: HttpRequest) -> bytes:
    """The body, refused (413) as soon as it is known to pass MAX_BYTES, before reading it all."""
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > MAX_BYTES:
        raise FrameError(413, f"the frame is {int(declared) / 2**20:.1f} MB: at most {_MB} MB")
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BYTES:
            raise FrameError(413, f"the frame is over {_MB} MB: send a smaller one")
        chunks.append(chunk)
    return b"".join(chunks)
