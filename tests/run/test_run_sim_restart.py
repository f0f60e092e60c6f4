"""A real `rdbot sim` killed with SIGKILL at a room's door comes back there and records no false delivery.

The process is started as a newcomer starts it, driven over its HTTP API and WebSocket as the
dashboard drives it, killed with SIGKILL at the door, and started again on the same data folder.
"""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from api_call import api_call, wait_for
from websockets.sync.client import connect

from rdbot.run.simworld import SIM_WORLD
from rdbot.sites import demo_site

ROOM = "F-030"  # 4 m from the kitchen
STAFF = {"user": "infirmier", "pass": "soins123"}
WAIT_S = 180.0  # a hang guard, not a timing check


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Sim:
    """One `rdbot sim` process on a data folder, and a staff client of its API."""

    def __init__(self, data: Path, log: Path) -> None:
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log = log
        self.process = subprocess.Popen(
            [sys.executable, "-m", "rdbot", "sim", "--port", str(self.port), "--data", str(data),
             "--speed", "4", "--people", "0"],
            stdout=log.open("w"), stderr=subprocess.STDOUT,
        )
        deadline = time.monotonic() + WAIT_S
        while "stop with Ctrl+C" not in log.read_text():
            assert self.process.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.2)
        self.staff = self.log_in("staff", STAFF)

    def call(self, method: str, path: str, token: str | None = None, **kw: Any) -> tuple[int, dict[str, Any]]:
        return api_call(self.url, method, path, token, timeout=30, **kw)

    def log_in(self, role: str, form: dict[str, str]) -> str:
        status, answer = self.call("POST", f"/auth?role={role}", form=form)
        assert status == 200, answer
        return answer["token"]

    def status(self) -> dict[str, Any]:
        return self.call("GET", "/status", self.staff)[1]

    def wait(self, what: str, check: Any) -> dict[str, Any]:
        return wait_for(self.status, check, what, WAIT_S, lambda: self.log.read_text()[-3000:])

    def send(self, token: str, frames: list[dict[str, Any]], until: str) -> dict[str, Any]:
        with connect(f"ws://127.0.0.1:{self.port}/ws?token={token}") as ws:
            for frame in frames:
                ws.send(json.dumps(frame))
            deadline = time.monotonic() + WAIT_S
            while time.monotonic() < deadline:
                message = json.loads(ws.recv(timeout=WAIT_S))
                if message["action"] in (until, "error"):
                    return message
        raise AssertionError(f"no {until} on the socket")

    def order_row(self, order_id: str) -> dict[str, Any]:
        return {o["id"]: o for o in self.call("GET", "/orders", self.staff)[1]["orders"]}[order_id]

    def events(self, order_id: str) -> list[tuple[str, str]]:
        rows = self.call("GET", "/audit?limit=1000", self.staff)[1]["audit"]
        return [(r["event"], r["detail"]) for r in rows if r["order_id"] == order_id]  # oldest first


def _near(truth: dict[str, float], x: float, y: float) -> float:
    return math.hypot(truth["x"] - x, truth["y"] - y)


def test_a_sim_killed_at_the_door_comes_back_there_with_its_tray_and_delivers_only_on_the_code(tmp_path):
    data = tmp_path / "data"
    door = demo_site().place(ROOM)
    kitchen = demo_site().place("kitchen")
    sim = Sim(data, tmp_path / "first.log")
    try:
        assert sim.call("POST", "/orders", sim.staff, body={"room": ROOM, "id": "R1"})[1]["ok"]
        sim.wait("a tray at the kitchen", lambda s: s["state"] == "WAITING_LOADING" and s["button"] == 1)
        assert sim.send(sim.staff, [{"action": "kitchen_loaded"}], "ack")["action"] == "ack"
        before = sim.wait("the door", lambda s: s["state"] == "WAITING_DELIVERY")["sim"]["truth"]
        assert _near(before, door.x, door.y) < 1.5
        time.sleep(1.0)  # a saved world (once a simulated second) of the robot standing at the door
    finally:
        sim.process.kill()  # SIGKILL: no clean-up of any kind
        sim.process.wait()
    assert (data / SIM_WORLD).is_file()

    sim = Sim(data, tmp_path / "second.log")
    try:
        status = sim.wait("the brain's first tray reading", lambda s: s["state"] == "WAITING_DELIVERY")
        after = status["sim"]["truth"]
        assert _near(after, before["x"], before["y"]) < 0.3, (before, after)  # not back at the kitchen
        assert _near(after, kitchen.x, kitchen.y) > 2.0
        assert status["button"] == 1  # the tray came back with the world
        time.sleep(3.0)  # the ward's hands would take a tray from an open hatch within 2 s
        assert sim.order_row("R1")["status"] == "loaded"  # no delivery without the code
        patient = sim.log_in("patient", {"room": ROOM, "pin": "0030"})
        code = {o["id"]: o for o in sim.call("GET", "/orders", patient)[1]["orders"]}["R1"]["code"]
        keys = [{"action": "keypad", "key": key} for key in [*code, "*"]]
        assert sim.send(patient, keys, "delivery_confirmed")["action"] == "delivery_confirmed"
        assert sim.order_row("R1")["status"] == "delivered"
        events = [event for event, _ in sim.events("R1")]
        assert events.count("delivered") == 1
        sequence = [e for e in events if e in ("code_attempt", "hatch_opened", "tray_removed", "delivered")]
        assert sequence == ["code_attempt", "hatch_opened", "tray_removed", "delivered"], events
        assert "resumed" in events
    finally:
        sim.process.kill()
        sim.process.wait()
