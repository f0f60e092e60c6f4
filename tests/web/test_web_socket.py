"""The WebSocket /ws: SPEC §5's messages both ways, authentication, and what each role may receive."""

import json

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from conftest import TEST_HOSTS, WardService, login
from rdbot.web.app import create_app


def until(ws, action: str) -> list[dict]:
    """Every message up to and including the first `action`."""
    seen = []
    while True:
        message = ws.receive_json()
        seen.append(message)
        if message["action"] == action:
            return seen


def drain(ws) -> list[dict]:
    """Everything the socket holds now: ping, and read up to the pong."""
    ws.send_json({"action": "ping"})
    return until(ws, "pong")[:-1]


def test_a_socket_opens_with_hello_map_info_and_a_snapshot(client):
    login(client)
    with client.websocket_connect("/ws") as ws:
        hello, map_info, snapshot = ws.receive_json(), ws.receive_json(), ws.receive_json()
    assert hello == {"action": "hello", "role": "staff", "name": "admin", "room": None, "simulation": True}
    assert map_info["action"] == "map_info" and map_info["rooms"] and map_info["markers"]
    assert snapshot["action"] == "snapshot" and snapshot["state"] == "MISSION_IDLE"


def test_the_token_query_parameter_authenticates_scripts(client):
    token = login(client)
    client.cookies.clear()
    with client.websocket_connect(f"/ws?token={token}") as ws:
        assert ws.receive_json()["role"] == "staff"


def test_without_a_session_the_socket_says_why_and_closes(client):
    with client.websocket_connect("/ws?token=forged") as ws:
        assert "log in" in ws.receive_json()["msg"]
        with pytest.raises(WebSocketDisconnect) as closed:
            ws.receive_json()
    assert closed.value.code == 4401


def test_a_socket_from_another_site_is_refused(client):
    login(client)
    with (
        pytest.raises(WebSocketDisconnect) as refused,
        client.websocket_connect("/ws", headers={"Origin": "http://evil.example"}) as ws,
    ):
        ws.receive_json()
    assert refused.value.code == 4403


def test_staff_delivery_over_the_socket(client, service):
    login(client)
    with client.websocket_connect("/ws") as ws:
        until(ws, "snapshot")
        ws.send_json({"action": "new_order", "order": {"id": "a1", "room": "F-024", "status": "new"}})
        seen = until(ws, "ack")
        names = [m["action"] for m in seen]
        assert "order_code" in names and "status_update" in names and "robot_status" in names
        code = next(m for m in seen if m["action"] == "order_code")["code"]
        service.advance(0.2)
        assert any(m["action"] == "status_update" for m in drain(ws))  # arrived at the kitchen
        ws.send_json({"action": "kitchen_loaded"})
        assert until(ws, "ack")[-1]["request"] == "kitchen_loaded"
        service.advance(5.0)
        moved = drain(ws)
        assert sum(m["action"] == "robot_pos" for m in moved) >= 5 * 4  # at least 5 a second
        assert service.machine.state == "WAITING_DELIVERY"
        for key in code + "*":
            ws.send_json({"action": "keypad", "key": key})
            until(ws, "ack")
        service.advance(0.2)
        confirmed = drain(ws)
        assert any(m["action"] == "delivery_confirmed" for m in confirmed)


def test_orders_cancelled_and_refusals_over_the_socket(client):
    login(client)
    with client.websocket_connect("/ws") as ws:
        until(ws, "snapshot")
        ws.send_json({"action": "new_order", "order": {"id": "a1", "room": "F-024"}})
        until(ws, "ack")
        ws.send_json({"action": "new_order", "order": {"id": "b2", "room": "F-032"}})
        assert any(m["action"] == "order_queued" for m in until(ws, "ack"))
        ws.send_json({"action": "order_cancelled", "id": "b2"})
        until(ws, "ack")
        ws.send_json({"action": "kitchen_loaded"})
        refused = until(ws, "error")[-1]
        assert refused["request"] == "kitchen_loaded" and refused["msg"]


@pytest.mark.parametrize(
    ("frame", "needle"),
    [
        ("{not json", "not JSON"),
        ("[1, 2]", "JSON object"),
        ('{"no": "action"}', "JSON object"),
        ('{"action": "dance"}', "unknown action"),
        ('{"action": "new_order", "order": {"room": "F-999"}}', "unknown room"),
        ('{"action": "new_order", "order": "F-024"}', "order"),
        ('{"action": "order_cancelled"}', "id"),
        ('{"action": "keypad", "key": "X"}', "key"),
        ('{"action": "keypad", "key": ["1"]}', "key"),
        (json.dumps({"action": "hello", "pad": "x" * 20_000}), "too long"),
    ],
)
def test_bad_frames_get_an_error_and_the_socket_stays_up(client, frame, needle):
    login(client)
    with client.websocket_connect("/ws") as ws:
        until(ws, "snapshot")
        ws.send_text(frame)
        error = until(ws, "error")[-1]
        assert needle in error["msg"]
        ws.send_json({"action": "hello"})
        assert until(ws, "hello")[-1]["role"] == "staff"


def test_binary_frames_get_an_error(client):
    login(client)
    with client.websocket_connect("/ws") as ws:
        until(ws, "snapshot")
        ws.send_bytes(b"\x00\x01")
        assert "text" in until(ws, "error")[-1]["msg"]


def test_patients_may_only_use_the_keypad(client):
    login(client, "patient")
    with client.websocket_connect("/ws") as ws:
        until(ws, "snapshot")
        for action in ("new_order", "kitchen_loaded", "order_cancelled", "unlock_keypad"):
            ws.send_json({"action": action, "id": "a1", "order": {"room": "F-024"}})
            assert "not allowed for a patient" in until(ws, "error")[-1]["msg"]


def test_a_patient_socket_carries_nothing_of_another_room(client, service):
    staff_token = login(client)
    client.cookies.clear()
    patient_token = login(client, "patient", room="F-032", pin="0032")
    client.cookies.clear()
    with (
        client.websocket_connect(f"/ws?token={patient_token}") as patient,
        client.websocket_connect(f"/ws?token={staff_token}") as staff,
    ):
        until(patient, "snapshot")
        until(staff, "snapshot")
        staff.send_json({"action": "new_order", "order": {"id": "other", "room": "F-024"}})
        other_code = next(m for m in until(staff, "ack") if m["action"] == "order_code")["code"]
        staff.send_json({"action": "new_order", "order": {"id": "mine", "room": "F-032"}})
        my_code = next(m for m in until(staff, "ack") if m["action"] == "order_code")["code"]
        service.advance(0.2)
        staff.send_json({"action": "kitchen_loaded"})
        until(staff, "ack")
        service.advance(3.0)
        patient.send_json({"action": "hello"})
        seen = [m for m in drain(patient) if m["action"] != "map_info"]  # the plan names every room
        text = json.dumps(seen)
        assert "F-024" not in text and "other" not in text and other_code not in text
        assert not any(m["action"] in ("robot_pos", "alert") for m in seen)
        assert any(m.get("code") == my_code for m in seen)  # their own code, and only it
        assert {m["action"] for m in seen} >= {"order_code", "order_queued"}


def test_a_patient_sees_the_robot_approach_their_room(client, service):
    staff_token = login(client)
    client.cookies.clear()
    patient_token = login(client, "patient")
    with client.websocket_connect(f"/ws?token={patient_token}") as patient:
        until(patient, "snapshot")
        client.post(
            "/orders", json={"room": "F-024", "id": "a1"}, headers={"Authorization": f"Bearer {staff_token}"}
        )
        service.advance(0.2)
        patient_ws_status = drain(patient)
        assert any(m["action"] == "status_update" for m in patient_ws_status)
        client.cookies.clear()
        with client.websocket_connect(f"/ws?token={staff_token}") as staff:
            until(staff, "snapshot")
            staff.send_json({"action": "kitchen_loaded"})
            until(staff, "ack")
        service.advance(1.0)
        assert any(m["action"] == "robot_pos" for m in drain(patient))


def test_logging_out_closes_the_sockets_of_that_session(service, accounts, clock):
    app = create_app(service, accounts, clock=clock, status_period_s=0.01, allowed_hosts=TEST_HOSTS)
    with TestClient(app) as client:
        token = login(client)
        with client.websocket_connect("/ws") as ws:
            until(ws, "snapshot")
            client.post("/logout", headers={"Authorization": f"Bearer {token}"})
            with pytest.raises(WebSocketDisconnect) as closed:
                until(ws, "never")
    assert closed.value.code == 4401


def test_the_keypad_is_refused_outside_simulation(accounts, clock):
    app = create_app(WardService(simulation=False), accounts, clock=clock, allowed_hosts=TEST_HOSTS)
    with TestClient(app) as client:
        login(client)
        with client.websocket_connect("/ws") as ws:
            until(ws, "snapshot")
            ws.send_json({"action": "keypad", "key": "1"})
            assert "only in simulation" in until(ws, "error")[-1]["msg"]
