"""The HTTP API of SPEC §5 and what the dashboard needs: every endpoint and every bad input."""

import io

import pytest
from fastapi.testclient import TestClient
from PIL import Image

from conftest import ROOMS, TEST_HOSTS, login
from rdbot.web.app import create_app


def test_health_needs_no_log_in(client):
    response = client.get("/health")
    assert response.status_code == 200
    assert response.json() == {"ok": True, "simulation": True}


@pytest.mark.parametrize("path", ["/status", "/orders", "/map", "/map.png", "/me", "/audit", "/aruco?id=29"])
def test_everything_else_needs_a_log_in(client, path):
    response = client.get(path)
    assert response.status_code == 401
    assert response.json()["ok"] is False
    assert "log in" in response.json()["msg"]


def test_staff_log_in_with_form_fields_sets_a_strict_http_only_cookie(client):
    response = client.post("/auth?role=staff", data={"user": "admin", "pass": "robot2024"})
    assert response.status_code == 200
    body = response.json()
    assert body["ok"] is True and body["role"] == "staff" and len(body["token"]) >= 40
    cookie = response.headers["set-cookie"].lower()
    assert "httponly" in cookie and "samesite=strict" in cookie and "path=/" in cookie
    assert client.get("/status").status_code == 200  # the cookie is enough


@pytest.mark.parametrize(
    "query", ["role=staff&user=admin&pass=robot2024", "role=patient&room=F-032&pin=0032", "role=staff&pass=x"]
)
def test_credentials_in_the_url_are_refused_where_proxies_would_log_them(client, query):
    response = client.post(f"/auth?{query}", data={"user": "infirmier", "pass": "soins123"})
    assert response.status_code == 400 and "never in the URL" in response.json()["msg"]
    assert "token" not in response.json() and "set-cookie" not in response.headers


@pytest.mark.parametrize("typed", ["f-024", " F-024 ", "F024", "f 024"])
def test_a_patient_may_type_the_room_as_a_phone_keyboard_offers_it(client, typed):
    response = client.post("/auth?role=patient", data={"room": typed, "pin": "0024"})
    assert response.status_code == 200 and response.json()["room"] == "F-024"
    assert client.get("/status").json()["room"] == "F-024"


@pytest.mark.parametrize(
    ("role", "fields"),
    [
        ("staff", {"user": "admin", "pass": "wrong"}),
        ("staff", {"user": "nobody", "pass": "robot2024"}),
        ("patient", {"room": "F-024", "pin": "0032"}),
        ("patient", {"room": "F-999", "pin": "0999"}),
    ],
)
def test_wrong_credentials_get_401_and_no_cookie(client, role, fields):
    response = client.post(f"/auth?role={role}", data=fields)
    assert response.status_code == 401
    assert response.json()["ok"] is False and response.json()["msg"]
    assert "set-cookie" not in response.headers


@pytest.mark.parametrize(
    "query", ["/auth?role=doctor", "/auth", "/auth?role=staff", "/auth?role=patient"]
)
def test_bad_role_or_missing_fields_get_400(client, query):
    response = client.post(query)
    assert response.status_code == 400
    assert response.json()["ok"] is False and response.json()["msg"]


def test_five_failures_for_an_account_lock_it_from_every_client(service, accounts, clock):
    app = create_app(service, accounts, clock=clock, allowed_hosts=TEST_HOSTS)
    with TestClient(app, client=("10.0.0.1", 1)) as first, TestClient(app, client=("10.0.0.2", 1)) as second:
        for _ in range(5):
            assert first.post("/auth?role=staff", data={"user": "admin", "pass": "x"}).status_code == 401
        locked = second.post("/auth?role=staff", data={"user": "admin", "pass": "robot2024"})
        assert locked.status_code == 429
        assert int(locked.headers["retry-after"]) > 0 and "try again" in locked.json()["msg"]
        assert (
            second.post("/auth?role=staff", data={"user": "infirmier", "pass": "soins123"}).status_code == 200
        )
        clock.now += int(locked.headers["retry-after"])
        assert second.post("/auth?role=staff", data={"user": "admin", "pass": "robot2024"}).status_code == 200


def test_five_failures_from_a_client_lock_that_client_out_of_every_account(service, accounts, clock):
    app = create_app(service, accounts, clock=clock, allowed_hosts=TEST_HOSTS)
    with TestClient(app, client=("10.0.0.9", 1)) as guesser, TestClient(app, client=("10.0.0.3", 1)) as nurse:
        for room in ("F-024", "F-032", "F-041", "F-024", "F-032"):
            assert guesser.post("/auth?role=patient", data={"room": room, "pin": "1111"}).status_code == 401
        assert (
            guesser.post("/auth?role=staff", data={"user": "admin", "pass": "robot2024"}).status_code == 429
        )
        assert nurse.post("/auth?role=patient", data={"room": "F-041", "pin": "0041"}).status_code == 200


def test_bearer_token_authenticates_and_expires(client, clock):
    token = login(client)
    client.cookies.clear()
    assert client.get("/status", headers={"Authorization": f"Bearer {token}"}).status_code == 200
    assert client.get("/status", headers={"Authorization": "Bearer forged"}).status_code == 401
    clock.now += 13 * 3600
    assert client.get("/status", headers={"Authorization": f"Bearer {token}"}).status_code == 401


def test_logout_ends_the_session(client):
    token = login(client)
    assert client.post("/logout").json() == {"ok": True}
    assert client.get("/status", headers={"Authorization": f"Bearer {token}"}).status_code == 401


def test_cross_site_requests_with_the_cookie_are_refused(client):
    login(client)
    evil = {"Origin": "http://evil.example"}
    refused = client.post("/orders", json={"room": "F-024"}, headers=evil)
    assert refused.status_code == 403 and "cross-site" in refused.json()["msg"]
    assert (
        client.post("/auth?role=staff", data={"user": "admin", "pass": "robot2024"}, headers=evil).status_code
        == 403
    )
    same = {"Origin": "http://testserver"}
    assert client.post("/orders", json={"room": "F-024"}, headers=same).status_code == 201


def test_me_tells_who_is_logged_in_and_warns_staff_of_defaults(client):
    login(client)
    me = client.get("/me").json()
    assert me["role"] == "staff" and me["name"] == "admin" and me["simulation"] is True
    assert any("staff admin" in w for w in me["warnings"])
    assert me["defaults"] == {"staff": ["admin", "infirmier"], "pin_rooms": len(ROOMS)}
    login(client, "patient")
    assert not {"warnings", "defaults"} & set(client.get("/me").json())


def test_staff_status_has_position_state_sensors_battery_and_order(client):
    login(client)
    body = client.get("/status").json()
    for key in ("x", "y", "angle", "state", "sensors", "button", "battery", "order", "room", "queue", "path"):
        assert key in body
    assert body["state"] == "MISSION_IDLE"
    assert set(body["sensors"]) == {"left", "right", "front", "back"}
    assert "truth" in body["sim"] and body["sim"]["people"]


def test_patient_status_shows_only_their_own_delivery(client, service):
    login(client)
    client.post("/orders", json={"room": "F-024", "id": "a1"})
    client.post("/orders", json={"room": "F-032", "id": "b2"})
    login(client, "patient", room="F-032", pin="0032")
    mine = client.get("/status").json()
    assert mine["order"]["id"] == "b2" and mine["queue_position"] == 1 and len(mine["order"]["code"]) == 6
    assert "sensors" not in mine and "sim" not in mine and "queue" not in mine and mine["state"] is None
    assert "a1" not in client.get("/status").text and "F-024" not in client.get("/status").text
    login(client, "patient")  # F-024: the robot is serving it now
    served = client.get("/status").json()
    assert served["order"]["id"] == "a1" and served["queue_position"] == 0 and served["state"]
    assert "x" in served and "b2" not in client.get("/status").text


def test_orders_staff_see_all_patients_their_own(client):
    login(client)
    for order_id, room in (("a1", "F-024"), ("b2", "F-032"), ("c3", "F-024")):
        assert client.post("/orders", json={"room": room, "id": order_id}).status_code == 201
    staff = client.get("/orders").json()["orders"]
    assert {o["id"] for o in staff} == {"a1", "b2", "c3"}
    assert all({"id", "room", "status"} <= o.keys() for o in staff)
    assert len(client.get("/orders?limit=1").json()["orders"]) == 1
    login(client, "patient")
    mine = client.get("/orders").json()["orders"]
    assert {o["id"] for o in mine} == {"a1", "c3"}
    assert all(o["room"] == "F-024" for o in mine)


def test_an_order_without_an_id_gets_one(client):
    login(client)
    created = client.post("/orders", json={"room": "F-041"})
    assert created.status_code == 201
    assert created.json()["order"]["id"] and created.json()["order"]["room"] == "F-041"
    assert "code" not in created.json()["order"]


@pytest.mark.parametrize(
    "body",
    [
        {"room": "F-999"},
        {},
        {"room": 24},
        {"room": "F-024", "id": "white space"},
        {"room": "F-024", "id": "x" * 41},
    ],
)
def test_bad_orders_get_400_with_a_message(client, body):
    login(client)
    response = client.post("/orders", json=body)
    assert response.status_code == 400
    assert response.json()["ok"] is False and response.json()["msg"]


def test_an_order_body_that_is_not_json_gets_400(client):
    login(client)
    response = client.post("/orders", content=b"{room", headers={"content-type": "application/json"})
    assert response.status_code == 400 and response.json()["ok"] is False


def test_refusals_of_the_robot_get_409_with_its_reason(client):
    login(client)
    assert client.post("/orders", json={"room": "F-024", "id": "dup"}).status_code == 201
    duplicate = client.post("/orders", json={"room": "F-024", "id": "dup"})
    assert duplicate.status_code == 409 and "already used" in duplicate.json()["msg"]
    for n in range(5):
        assert client.post("/orders", json={"room": "F-032", "id": f"q{n}"}).status_code == 201
    full = client.post("/orders", json={"room": "F-032", "id": "q5"})
    assert full.status_code == 409 and "queue is full" in full.json()["msg"]


def test_patients_may_not_order_cancel_or_read_the_audit(client):
    login(client)
    client.post("/orders", json={"room": "F-024", "id": "a1"})
    login(client, "patient")
    assert client.post("/orders", json={"room": "F-024"}).status_code == 403
    assert client.delete("/orders/a1").status_code == 403
    assert client.get("/audit").status_code == 403


def test_cancel_an_order(client, service):
    login(client)
    client.post("/orders", json={"room": "F-024", "id": "a1"})
    client.post("/orders", json={"room": "F-032", "id": "b2"})
    assert client.delete("/orders/b2").status_code == 200
    assert service.rows["b2"]["status"] == "cancelled"
    again = client.delete("/orders/b2")
    assert again.status_code == 409 and "already closed" in again.json()["msg"]
    assert client.delete("/orders/zz").status_code == 404
    assert client.delete("/orders/bad%20id").status_code == 400


def test_audit_shows_who_did_what(client):
    login(client)
    client.post("/orders", json={"room": "F-024", "id": "a1"})
    rows = client.get("/audit?limit=10").json()["audit"]
    created = [r for r in rows if r["event"] == "created"]
    assert created and created[0]["actor"] == "admin" and created[0]["order_id"] == "a1"
    assert client.get("/audit?limit=0").status_code == 400
    assert client.get("/audit?limit=many").status_code == 400


def test_map_metadata_and_image_agree(client, service):
    login(client)
    meta = client.get("/map").json()
    assert meta["width_m"] == pytest.approx(24.0) and meta["height_m"] == pytest.approx(14.0)
    assert {m["id"] for m in meta["markers"]} == {29, 24, 32, 41, 201}
    assert [r["name"] for r in meta["rooms"]] == list(ROOMS)
    response = client.get("/map.png")
    assert response.headers["content-type"] == "image/png"
    image = Image.open(io.BytesIO(response.content))
    assert image.size == (meta["image"]["width"], meta["image"]["height"])
    assert image.getpixel((0, 0)) < 100 and image.getpixel((40, 140)) > 200  # a wall, then the corridor


def test_aruco_from_staff_recalibrates_the_robot(client, service):
    login(client)
    seen = client.get("/aruco?id=24")
    assert seen.status_code == 200 and seen.json()["ok"] is True
    body = client.get("/status").json()
    assert (body["x"], body["y"]) == (pytest.approx(8.0), pytest.approx(7.0))


@pytest.mark.parametrize(
    ("query", "needle"),
    [
        ("", "id"),
        ("?id=abc", "id"),
        ("?id=2.5", "id"),
        ("?id=250", "id (query)"),
        ("?id=-1", "id (query)"),
        ("?id=29&range=1", "bearing"),
        ("?id=29&range=-1", "range"),
        ("?id=29&range=nan", "range"),
        ("?id=29&bearing=10", "range"),
        ("?id=29&range=1&bearing=400", "bearing"),
        ("?id=29&range=1&yaw=inf", "yaw"),
    ],
)
def test_aruco_bad_input_gets_400_naming_the_field(client, query, needle):
    login(client)
    response = client.get("/aruco" + query)
    assert response.status_code == 400
    assert needle in response.json()["msg"]


def test_aruco_unknown_marker_is_reported(client):
    login(client)
    response = client.get("/aruco?id=77")
    assert response.status_code == 409 and "unknown marker 77" in response.json()["msg"]


def test_aruco_accepts_the_camera_token_and_refuses_patients(client, accounts):
    token = accounts.new_camera_token()
    assert client.get(f"/aruco?id=29&token={token}").status_code == 200
    assert client.get(
        "/aruco?id=29&range=2.1&bearing=-5&yaw=3", headers={"Authorization": f"Bearer {token}"}
    ).json()["ok"]
    assert client.get("/aruco?id=29&token=guess").status_code == 401
    login(client, "patient")
    assert client.get("/aruco?id=29").status_code == 401


def test_unknown_paths_and_methods_get_json_errors(client):
    missing = client.get("/nowhere")
    assert missing.status_code == 404 and missing.json()["ok"] is False and "/docs" in missing.json()["msg"]
    wrong = client.put("/status")
    assert wrong.status_code == 405 and wrong.json()["ok"] is False


def test_openapi_and_docs_are_served(client):
    schema = client.get("/openapi.json").json()
    for path in (
        "/aruco",
        "/status",
        "/auth",
        "/orders",
        "/orders/{order_id}",
        "/map",
        "/map.png",
        "/audit",
        "/health",
    ):
        assert path in schema["paths"]
    assert client.get("/docs").status_code == 200


def test_the_schema_documents_a_bad_request_as_the_400_problem_the_api_sends(client):
    schema = client.get("/openapi.json").json()
    responses = [op["responses"] for ops in schema["paths"].values() for op in ops.values()]
    assert all("422" not in r for r in responses)
    order = schema["paths"]["/orders"]["post"]["responses"]["400"]
    assert order["content"]["application/json"]["schema"]["$ref"] == "#/components/schemas/Problem"
    login(client)
    refused = client.post("/orders", json={"room": 5})  # what a bad request really gets
    assert refused.status_code == 400 and refused.json()["ok"] is False and "room" in refused.json()["msg"]


def test_pages_carry_security_headers(client):
    page = client.get("/")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    assert "frame-ancestors 'none'" in page.headers["content-security-policy"]
    assert page.headers["x-content-type-options"] == "nosniff"


def test_the_page_holds_no_credentials(client):
    pages = [client.get(path) for path in ("/", "/static/app.js", "/static/i18n.js", "/static/map.js")]
    pages.append(client.get("/static/style.css"))
    assert all(page.status_code == 200 for page in pages)
    sources = [page.text for page in pages]
    for secret in ("robot2024", "soins123", "0024"):
        assert all(secret not in source for source in sources)
