"""Malformed, huge and hostile socket frames, and refusals, against a real uvicorn (issue 12, finding 5)."""

import contextlib
import json
import logging
from collections.abc import Iterator
from pathlib import Path

import pytest
import websockets.sync.client
from websockets.exceptions import ConnectionClosed

from conftest import FAST_KDF, ROOMS, RealServer, WardService, request
from rdbot.vocab import MAX_ECHO
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app
from rdbot.web.socket import MAX_BAD_FRAMES, MAX_WS_FRAME, MAX_WS_MESSAGE_BYTES

BAD_FRAMES = {
    "16,000 [": "[" * 16_000,
    "a 5,000-digit number": "1" * 5_000,
    "a 4,000-digit order id": '{"action": "new_order", "order": {"room": "F-024", "id": ' + "9" * 4000 + "}}",
    "a 10,000-letter action": '{"action": "' + "z" * 10_000 + '"}',
    "a 300-letter room": '{"action": "new_order", "order": {"room": "' + "F" * 300 + '"}}',
    "over the frame limit": '{"action": "ping", "pad": "' + "x" * MAX_WS_FRAME + '"}',
    "not JSON": "hello robot",
    "a list": '["action", "ping"]',
    "an action that is a number": '{"action": 5}',
    "a key that is an object": '{"action": "keypad", "key": {"a": [1, 2]}}',
    "binary": b"\x00\xff\x01",
    "invalid surrogate escape": '{"action": "\\ud800"}',
}


class LogRecords(logging.Handler):
    """Every record of the server's loggers (uvicorn's do not reach pytest's caplog)."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)

    def tracebacks(self) -> list[str]:
        return [r.getMessage() for r in self.records if r.exc_info or "Exception in ASGI" in r.getMessage()]


@pytest.fixture
def logs() -> Iterator[LogRecords]:
    handler = LogRecords()
    loggers = [logging.getLogger(name) for name in ("uvicorn", "uvicorn.error", "rdbot", "")]
    for logger in loggers:
        logger.addHandler(handler)
    yield handler
    for logger in loggers:
        logger.removeHandler(handler)


@pytest.fixture
def server(tmp_path: Path) -> Iterator[RealServer]:
    app = create_app(WardService(), open_accounts(tmp_path, ROOMS, FAST_KDF), status_period_s=3600.0)
    with RealServer(app) as running:
        yield running


def _token(server: RealServer, role: str = "staff") -> str:
    form = {"user": "admin", "pass": "robot2024"} if role == "staff" else {"room": "F-024", "pin": "0024"}
    return json.loads(request(server.port, "POST", f"/auth?role={role}", form=form)[1])["token"]


@contextlib.contextmanager
def _open(server: RealServer, token: str) -> Iterator[websockets.sync.client.ClientConnection]:
    """A dashboard's socket, past its greeting."""
    url = f"ws://127.0.0.1:{server.port}/ws?token={token}"
    with websockets.sync.client.connect(url, max_size=None, open_timeout=30) as ws:
        for expected in ("hello", "map_info", "snapshot"):
            assert json.loads(ws.recv(timeout=30))["action"] == expected
        yield ws


def _answers(ws: websockets.sync.client.ClientConnection) -> list[dict]:
    """Everything sent to this socket up to the answer to a ping (excluded)."""
    ws.send('{"action": "ping"}')
    seen = []
    while (message := json.loads(ws.recv(timeout=30)))["action"] != "pong":
        seen.append(message)
    return seen


def test_every_bad_frame_gets_exactly_one_short_error_and_the_socket_stays_open(server, logs):
    with _open(server, _token(server)) as ws:
        for name, frame in BAD_FRAMES.items():
            ws.send(frame)
            answers = _answers(ws)
            assert [a["action"] for a in answers] == ["error"], (name, answers)
            shown = json.dumps(answers[0])
            assert len(shown) < 2 * MAX_ECHO + 200, (name, shown)  # input quoted: 64 characters at most
    assert logs.tracebacks() == []


def test_a_message_over_the_servers_cap_closes_the_socket_as_too_big_without_a_traceback(server, logs):
    with _open(server, _token(server)) as ws:
        ws.send("x" * (MAX_WS_MESSAGE_BYTES + 1))
        with pytest.raises(ConnectionClosed) as closed:
            while True:
                ws.recv(timeout=30)
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009
    assert logs.tracebacks() == []


def test_a_client_that_keeps_sending_garbage_is_closed_with_1008(server, logs):
    with _open(server, _token(server)) as ws:
        for _ in range(MAX_BAD_FRAMES - 1):
            ws.send("[" * 2_000)
            assert [a["action"] for a in _answers(ws)] == ["error"]
        ws.send("[" * 2_000)
        assert json.loads(ws.recv(timeout=30))["action"] == "error"
        with pytest.raises(ConnectionClosed) as closed:
            ws.recv(timeout=30)
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1008
    assert logs.tracebacks() == []


def test_a_refusal_is_sent_once_and_only_to_its_sender(server):
    staff = _token(server)
    ward = _token(server, "patient")
    with _open(server, staff) as nurse, _open(server, staff) as other, _open(server, ward) as patient:
        nurse.send(json.dumps({"action": "new_order", "order": {"id": "d1", "room": "F-024"}}))
        assert [a["action"] for a in _answers(nurse) if a["action"] in ("ack", "error")] == ["ack"]
        _answers(other)
        _answers(patient)
        nurse.send(json.dumps({"action": "new_order", "order": {"id": "d1", "room": "F-024"}}))
        refusals = [a for a in _answers(nurse) if a["action"] in ("error", "robot_busy")]
        assert len(refusals) == 1 and "already used" in refusals[0]["msg"], refusals
        assert [a for a in _answers(other) if a["action"] in ("error", "robot_busy")] == []
        assert [a for a in _answers(patient) if a["action"] in ("error", "robot_busy")] == []
        # refused over HTTP: the 409 is the answer, no socket hears of it
        headers = {"Authorization": f"Bearer {staff}", "Content-Type": "application/json"}
        status, body = request(server.port, "POST", "/orders", body=b'{"room": "F-024", "id": "d1"}',
                               headers=headers)
        assert status == 409, body
        for ws in (nurse, other, patient):
            assert [a for a in _answers(ws) if a["action"] in ("error", "robot_busy")] == []


def test_a_full_queue_is_said_as_robot_busy_to_the_sender_alone(server):
    staff = _token(server)
    with _open(server, staff) as nurse, _open(server, staff) as other:
        refusals: list[dict] = []
        for i in range(10):
            nurse.send(json.dumps({"action": "new_order", "order": {"id": f"q{i}", "room": "F-032"}}))
            refusals += [a for a in _answers(nurse) if a["action"] in ("error", "robot_busy")]
        assert [a["action"] for a in refusals] == ["robot_busy"] * 4  # one running, five queued
        assert [a for a in _answers(other) if a["action"] in ("error", "robot_busy")] == []
