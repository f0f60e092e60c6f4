"""Bodies, echoes, Allow headers and documented statuses (issue 12, findings 6-7)."""

import http.client
import json
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi import FastAPI

from conftest import FAST_KDF, ROOMS, RealServer, WardService, login, request
from rdbot.vocab import MAX_ECHO, quoted
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app
from rdbot.web.limits import JSON_BODY_LIMIT


@pytest.fixture
def served(tmp_path: Path) -> Iterator[tuple[RealServer, str]]:
    app = create_app(WardService(), open_accounts(tmp_path, ROOMS, FAST_KDF))
    with RealServer(app) as server:
        token = json.loads(request(server.port, "POST", "/auth?role=staff",
                                   form={"user": "admin", "pass": "robot2024"})[1])["token"]
        yield server, token


def _order(server: RealServer, token: str, body: bytes) -> tuple[int, str]:
    headers = {"Authorization": f"Bearer {token}", "Content-Type": "application/json"}
    return request(server.port, "POST", "/orders", body=body, headers=headers)


def test_a_5_mb_order_id_gets_a_short_413(served):
    server, token = served
    status, body = _order(server, token, b'{"room": "F-024", "id": "' + b"a" * 5_000_000 + b'"}')
    assert status == 413 and len(body) < 200, body[:300]
    assert json.loads(body)["ok"] is False and f"{JSON_BODY_LIMIT // 1024} KB" in json.loads(body)["msg"]


def test_a_body_just_over_16_kb_is_refused_and_one_just_under_is_read(served):
    server, token = served
    padding = JSON_BODY_LIMIT - len(b'{"room": "F-024", "id": ""}')
    assert _order(server, token, b'{"room": "F-024", "id": "' + b"b" * (padding + 1) + b'"}')[0] == 413
    status, body = _order(server, token, b'{"room": "F-024", "id": "' + b"b" * padding + b'"}')
    assert status == 400 and len(body) < 400, body[:500]  # read, refused for the id, not echoed


def test_a_body_sent_without_a_length_is_cut_at_the_limit(served):
    server, token = served
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
    chunks = (b"x" * 4096 for _ in range(64))  # 256 KB, chunked: no Content-Length to refuse at once
    connection.request("POST", "/orders", body=chunks, encode_chunked=True,
                       headers={"Authorization": f"Bearer {token}", "Content-Type": "application/json"})
    response = connection.getresponse()
    assert response.status == 413 and json.loads(response.read())["ok"] is False
    connection.close()


def test_a_log_in_form_over_16_kb_is_refused(served):
    server, _token = served
    status, body = request(server.port, "POST", "/auth?role=staff",
                           form={"user": "admin", "pass": "p" * JSON_BODY_LIMIT})
    assert status == 413, body


def test_the_camera_route_takes_frames_past_the_json_limit_and_no_more_than_5_mb(tmp_path: Path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    token = accounts.new_camera_token()
    app = create_app(WardService(), accounts)
    assert isinstance(app, FastAPI)
    with RealServer(app) as server:
        frame = f"/camera/frame?token={token}"
        junk = b"\xff\xd8" + b"\x00" * (2 * 2**20)  # 2 MB: far past the 16 KB of JSON, under a frame's 5 MB
        status, body = request(server.port, "POST", frame, body=junk, headers={"Content-Type": "image/jpeg"})
        assert status == 400 and "413" not in body  # read whole, then refused as a damaged image
        status, body = request(server.port, "POST", frame, body=b"\x00" * (6 * 2**20),
                               headers={"Content-Type": "image/jpeg"})
        assert status == 413 and "5 MB" in body


@pytest.mark.parametrize("frame", [
    {"action": "new_order", "order": {"room": "F" * 5000}},
    {"action": "new_order", "order": {"room": "F-024", "id": "é" * 5000}},
    {"action": "k" * 5000},
    {"action": "keypad", "key": "7" * 5000},
])
def test_error_messages_quote_at_most_64_characters_of_the_input(client, frame):
    login(client)
    with client.websocket_connect("/ws") as ws:
        for _ in range(3):
            ws.receive_json()
        ws.send_json(frame)
        error = ws.receive_json()
    assert error["action"] == "error" and len(error["msg"]) < 300 + MAX_ECHO, error


def test_quoted_cuts_long_input_and_says_how_long_it_was():
    assert quoted("F-024") == "'F-024'"
    long = quoted("x" * 5_000_000)
    assert len(long) < MAX_ECHO + 40 and "5000002 characters" in long


def test_a_cancel_of_an_id_too_long_is_a_short_400(client):
    login(client)
    response = client.delete("/orders/" + "z" * 5000)
    assert response.status_code == 400 and len(response.text) < 400


@pytest.mark.parametrize(("method", "path", "allowed"), [
    ("PUT", "/orders", "GET, POST"),
    ("PATCH", "/orders/o-1", "DELETE"),
    ("DELETE", "/status", "GET"),
    ("GET", "/auth", "POST"),
])
def test_a_405_names_every_method_the_path_takes(client, method, path, allowed):
    login(client)
    response = client.request(method, path)
    assert response.status_code == 405 and response.headers["allow"] == allowed
    assert response.json()["ok"] is False


def test_aruco_with_range_alone_is_a_400_as_documented(client):
    login(client)
    response = client.get("/aruco?id=29&range=1")
    assert response.status_code == 400 and "bearing" in response.json()["msg"]


def test_the_log_in_schema_takes_credentials_in_the_body_only(client):
    schema = client.get("/openapi.json").json()["paths"]["/auth"]["post"]
    assert [p["name"] for p in schema["parameters"]] == ["role"]
    assert schema["parameters"][0]["schema"]["enum"] == ["staff", "patient"]
    assert schema["requestBody"]["required"] is True
    assert {"413", "429", "503"} <= set(schema["responses"])
