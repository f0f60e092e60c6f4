"""The app over the issue-6 runner's BrainService: the real brain, store and simulated floor-f."""

import pytest
from fastapi.testclient import TestClient

from conftest import FAST_KDF, TEST_HOSTS, login
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.sites import demo_site
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app


@pytest.fixture
def sim(tmp_path):
    site = demo_site()
    simulation = Simulation(site, tmp_path / "rdbot.sqlite", SimOptions(seed=3, scripted=False))
    yield simulation
    simulation.close()


@pytest.fixture
def sim_client(sim, tmp_path):
    app = create_app(sim.service, open_accounts(tmp_path, sim.site.rooms, FAST_KDF), status_period_s=3600.0,
                     allowed_hosts=TEST_HOSTS)
    with TestClient(app) as client:
        yield client


def test_an_order_over_http_is_stored_driven_and_seen_by_its_patient_only(sim, sim_client):
    staff = login(sim_client)
    created = sim_client.post("/orders", json={"room": "F-030", "id": "w1"})
    assert created.status_code == 201 and created.json()["order"]["id"] == "w1"
    assert [o["id"] for o in sim.service.orders()] == ["w1"]  # persisted before the answer
    assert sim.run_for(120, until=lambda: sim.state == "WAITING_LOADING")
    status = sim_client.get("/status").json()
    assert status["state"] == "WAITING_LOADING" and status["order"]["id"] == "w1"
    assert status["sensors"]["front"] is not None and "truth" in status["sim"]

    sim_client.cookies.clear()
    login(sim_client, "patient", room="F-030", pin="0030")
    mine = sim_client.get("/status").json()
    assert mine["order"]["id"] == "w1" and len(mine["order"]["code"]) == 6 and mine["queue_position"] == 0
    login(sim_client, "patient", room="F-024", pin="0024")
    assert sim_client.get("/status").json()["order"] is None
    assert sim_client.get("/orders").json()["orders"] == []

    headers = {"Authorization": f"Bearer {staff}"}
    events = [row["event"] for row in sim_client.get("/audit", headers=headers).json()["audit"]]
    assert "created" in events and "arrived" in events


def test_the_phone_camera_recalibrates_the_real_brain(sim_client, sim):
    login(sim_client)
    seen = sim_client.get("/aruco?id=32")
    assert seen.status_code == 200
    status = sim_client.get("/status").json()
    marker = sim.site.markers[32]  # the robot stands at the kitchen, 18 m away: the pose jumps
    assert abs(status["x"] - marker.x) < 3 and abs(status["y"] - marker.y) < 3
    unknown = sim_client.get("/aruco?id=99")
    assert unknown.status_code == 409 and "registry" in unknown.json()["msg"]


def test_the_floor_plan_of_floor_f(sim_client):
    login(sim_client)
    meta = sim_client.get("/map").json()
    assert meta["name"] == "floor-f" and 19 < meta["width_m"] < 22 and 54 < meta["height_m"] < 58
    assert {r["name"] for r in meta["rooms"]} >= {"F-024", "F-041"}
    assert max(meta["image"]["width"], meta["image"]["height"]) <= 2000
    assert sim_client.get("/map.png").content[:8] == b"\x89PNG\r\n\x1a\n"
