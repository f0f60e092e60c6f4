"""POST /camera/frame and GET /camera: frames in, sightings out, the brain recalibrated as by GET /aruco."""

from __future__ import annotations

import io

import numpy as np
import pytest
from fastapi.testclient import TestClient
from PIL import Image

from conftest import FAST_KDF, TEST_HOSTS, login
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.sites import demo_site
from rdbot.vision import CameraModel
from rdbot.vision.frames import MAX_BYTES, encode_frame
from rdbot.vision.render import Look, Placement, render
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app

CAMERA = CameraModel.pinhole(640, 480)
JPEG = {"Content-Type": "image/jpeg"}


def _frame(*placements: Placement, kind: str = "JPEG") -> bytes:
    return encode_frame(render(CAMERA, list(placements), 0.15, look=Look(noise=2, blur_px=0.5)), kind)


def test_staff_posts_a_frame_and_the_robot_jumps_to_the_marker(client, service):
    login(client)
    jpeg = _frame(Placement(24, 1.2, 5, 0))
    answer = client.post("/camera/frame", content=jpeg, headers=JPEG)
    assert answer.status_code == 200, answer.text
    body = answer.json()
    assert body["ok"] is True and body["size"] == [640, 480] and body["ms"] > 0
    (marker,) = body["markers"]
    assert marker["id"] == 24 and marker["applied"] is True
    assert marker["range_m"] == pytest.approx(1.2, abs=0.05)
    assert marker["bearing_deg"] == pytest.approx(5, abs=1)
    assert set(marker) == {"id", "range_m", "bearing_deg", "yaw_deg", "reprojection_px", "corners", "applied"}
    status = client.get("/status").json()
    assert (status["x"], status["y"]) == (pytest.approx(8.0), pytest.approx(7.0))
    assert service.frames == [(jpeg, "JPEG", [24])]  # the frame as sent, for a recorder


def test_unknown_markers_are_reported_not_applied_and_an_empty_frame_has_none(client, service):
    token = login(client)
    headers = {**JPEG, "Authorization": f"Bearer {token}"}
    client.cookies.clear()
    answer = client.post("/camera/frame", content=_frame(Placement(77, 1.0)), headers=headers).json()
    assert [(m["id"], m["applied"]) for m in answer["markers"]] == [(77, False)]
    assert (service.x, service.y) == (4.0, 7.0)  # unchanged
    headers["Content-Type"] = "image/png"
    png = client.post("/camera/frame", content=_frame(kind="PNG"), headers=headers)
    assert png.json() == {"ok": True, "markers": [], "size": [640, 480], "ms": png.json()["ms"]}


def test_the_camera_token_as_query_or_bearer_and_who_is_refused(client, accounts):
    token = accounts.new_camera_token()
    frame = _frame(Placement(29, 1.5))
    by_query = client.post(f"/camera/frame?token={token}", content=frame, headers=JPEG)
    assert by_query.json()["markers"][0]["applied"]
    bearer = {**JPEG, "Authorization": f"Bearer {token}"}
    assert client.post("/camera/frame", content=frame, headers=bearer).status_code == 200
    nobody = client.post("/camera/frame", content=frame, headers=JPEG)
    assert nobody.status_code == 401 and "POST /camera/frame: log in as staff" in nobody.json()["msg"]
    login(client, "patient")
    assert client.post("/camera/frame", content=frame, headers=JPEG).status_code == 401
    client.cookies.clear()
    codes = [client.post("/camera/frame?token=guess", content=frame, headers=JPEG).status_code
             for _ in range(6)]
    assert codes == [401] * 5 + [429]  # a patient's session is no guess; 5 wrong tokens: GET /aruco's limit
    assert client.get("/aruco?id=29&token=guess").status_code == 429


def test_a_cookie_from_another_site_is_refused(client):
    login(client)
    foreign = {**JPEG, "Origin": "https://evil.example"}
    answer = client.post("/camera/frame", content=_frame(Placement(29, 1.5)), headers=foreign)
    assert answer.status_code == 403 and "cross-site" in answer.json()["msg"]


def _png_of(width: int, height: int) -> bytes:
    out = io.BytesIO()
    Image.new("L", (width, height), 128).save(out, format="PNG")
    return out.getvalue()


@pytest.mark.parametrize(("body", "kind", "status", "needle"), [
    (b"", "image/jpeg", 400, "the body is empty"),
    (b"hello", "text/plain", 415, "send the frame as image/jpeg or image/png, not text/plain"),
    (b"hello", None, 415, "not no Content-Type"),
    (b"GIF89a....", "image/jpeg", 400, "not a JPEG image"),
    ("truncated", "image/jpeg", 400, "cannot be decoded (truncated or damaged"),
    ("wide", "image/png", 413, "4097×16 pixels: at most 4096 a side"),
    ("huge", "image/jpeg", 413, "at most 5 MB"),
])
def test_bad_frames_get_one_sentence_and_change_nothing(client, service, body, kind, status, needle):
    login(client)
    body = {"truncated": _frame(Placement(24, 1.0))[:3000], "wide": _png_of(4097, 16),
            "huge": b"\xff\xd8\xff" + bytes(MAX_BYTES)}.get(body, body)
    headers = {} if kind is None else {"Content-Type": kind}
    answer = client.post("/camera/frame", content=body, headers=headers)
    assert answer.status_code == status and answer.json()["ok"] is False
    assert needle in answer.json()["msg"] and "\n" not in answer.json()["msg"]
    assert (service.x, service.y) == (4.0, 7.0)


def test_the_page_needs_staff_or_the_token(client, accounts):
    assert client.get("/camera").status_code == 401
    token = accounts.new_camera_token()
    page = client.get(f"/camera?token={token}")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "default-src 'self'" in page.headers["content-security-policy"]
    login(client)
    assert client.get("/camera").status_code == 200


def _brain(tmp_path, name):
    sim = Simulation(demo_site(), tmp_path / f"{name}.sqlite", SimOptions(seed=5, scripted=False))
    app = create_app(sim.service, open_accounts(tmp_path / name, sim.site.rooms, FAST_KDF),
                     status_period_s=3600.0, allowed_hosts=TEST_HOSTS)
    return sim, app


def test_the_brain_recalibrates_from_a_frame_exactly_as_from_get_aruco(tmp_path):
    framed, framed_app = _brain(tmp_path, "frame")
    asked, asked_app = _brain(tmp_path, "aruco")
    try:
        with TestClient(framed_app) as by_frame, TestClient(asked_app) as by_aruco:
            login(by_frame), login(by_aruco)
            before = by_frame.get("/status").json()
            frame = _frame(Placement(29, 1.4, -6.0, 12.0))
            (seen,) = by_frame.post("/camera/frame", content=frame, headers=JPEG).json()["markers"]
            assert seen["id"] == 29 and seen["applied"] is True
            query = {"id": 29, "range": seen["range_m"], "bearing": seen["bearing_deg"],
                     "yaw": seen["yaw_deg"]}
            assert by_aruco.get("/aruco", params=query).status_code == 200
            after_frame, after_aruco = by_frame.get("/status").json(), by_aruco.get("/status").json()
    finally:
        framed.close()
        asked.close()
    pose = ("x", "y", "angle")
    assert [after_frame[k] for k in pose] == [after_aruco[k] for k in pose]
    assert [after_frame[k] for k in pose] != [before[k] for k in pose]
    assert np.isfinite([after_frame[k] for k in pose]).all()
