"""`rdbot brain` and `rdbot base` as two OS processes over a null-modem, in real time, as on the robot.

One rig for the module: the null-modem, the supervised brain (3 s watchdog, a NOTIFY_SOCKET we
bind, the virtual keypad) and a virtual base at 2x. Staff and patients use the brain's HTTP API
and WebSocket exactly as a dashboard does. Each test starts from MISSION_IDLE with its own orders.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path
from typing import Any

import pytest
from api_call import api_call, wait_for
from websockets.sync.client import connect

from rdbot.protocol import Command, Decoder, Telemetry, pty_pair
from rdbot.run.nullmodem import NullModem

STAFF = {"user": "infirmier", "pass": "soins123"}
NEAR_ROOM = "F-030"  # 4 m from the kitchen: a delivery takes about half a minute at 2x
WAIT_S = 120.0


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class _Notify:
    """A unix datagram socket standing in for systemd's, read by a thread so the sender never blocks."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.datagrams: list[bytes] = []
        self._socket = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self._socket.bind(str(path))
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        while True:
            try:
                self.datagrams.append(self._socket.recv(4096))
            except OSError:
                return

    def close(self) -> None:
        self._socket.close()


class Rig:
    """The running processes and a staff/patient client of the brain's API."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        data = tmp / "data"
        made = subprocess.run([sys.executable, "-m", "rdbot", "users", "--data", str(data), "camera-token"],
                              capture_output=True, text=True, check=True)
        token = made.stdout.strip().split()[-1]
        self.modem = NullModem().start()
        self.notify = _Notify(tmp / "notify")
        brain_a, base_b = self.modem.paths
        self.brain_log, self.brain_err = tmp / "brain.out", tmp / "brain.err"
        self.brain = subprocess.Popen(
            [sys.executable, "-m", "rdbot", "brain", "--site", "floor-f", "--serial", brain_a,
             "--port", str(self.port), "--data", str(data), "--watchdog-s", "3", "--virtual-base"],
            stdout=self.brain_log.open("w"), stderr=self.brain_err.open("w"),
            env={**os.environ, "NOTIFY_SOCKET": str(self.notify.path)},
        )
        self.base_log = tmp / "base.out"
        self.base = subprocess.Popen(
            [sys.executable, "-m", "rdbot", "base", "--site", "floor-f", "--serial", base_b,
             "--brain-url", self.url, "--camera-token", token, "--speed", "2"],
            stdout=self.base_log.open("w"), stderr=subprocess.STDOUT,
        )
        self._staff: str | None = None
        self.worker_pid(after=0)

    # -- processes -------------------------------------------------------------------------------

    def worker_pid(self, after: int) -> int:
        """The pid of the brain worker that announced itself ready after `after` earlier ones."""
        deadline = time.monotonic() + WAIT_S
        while time.monotonic() < deadline:
            pids = [int(p) for p in re.findall(r"brain ready \(pid (\d+)\)", self.brain_log.read_text())]
            if len(pids) > after:
                return pids[after]
            assert self.brain.poll() is None, self.logs()
            time.sleep(0.2)
        raise AssertionError(f"no brain worker ready\n{self.logs()}")

    def ready_count(self) -> int:
        return len(re.findall(r"brain ready", self.brain_log.read_text()))

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}"
                         for p in (self.brain_log, self.brain_err, self.base_log))

    def close(self) -> None:
        for proc in (self.base, self.brain):
            proc.send_signal(signal.SIGTERM)
        for proc in (self.base, self.brain):
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self.modem.close()
        self.notify.close()

    # -- the API, as a dashboard uses it -----------------------------------------------------------

    def call(self, method: str, path: str, token: str | None = None, **kw: Any) -> tuple[int, dict[str, Any]]:
        return api_call(self.url, method, path, token, timeout=10, **kw)

    def staff(self, method: str, path: str, **kw: Any) -> dict[str, Any]:
        """A staff call; logs in again when a restarted brain has forgotten the session."""
        deadline = time.monotonic() + WAIT_S
        while True:
            try:
                if self._staff is None:
                    self._staff = self.call("POST", "/auth?role=staff", form=STAFF)[1]["token"]
                status, answer = self.call(method, path, self._staff, **kw)
                if status != 401:
                    return answer
                self._staff = None
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                pass  # the brain is restarting
            assert time.monotonic() < deadline, f"{method} {path} never answered\n{self.logs()}"
            time.sleep(0.3)

    def status(self) -> dict[str, Any]:
        return self.staff("GET", "/status")

    def wait(self, what: str, check: Any) -> dict[str, Any]:
        return wait_for(self.status, check, what, WAIT_S, self.logs)

    def wait_state(self, state: str) -> dict[str, Any]:
        return self.wait(state, lambda s: s["state"] == state)

    def order(self, order_id: str, room: str = NEAR_ROOM) -> None:
        answer = self.staff("POST", "/orders", body={"room": room, "id": order_id})
        assert answer["ok"], answer

    def confirm_loaded(self) -> None:
        """The nurse sees the tray aboard (the ward's hands put it on) and presses "Loaded"."""
        self.wait("the tray on the button", lambda s: s["state"] == "WAITING_LOADING" and s["button"] == 1)
        self.staff("GET", "/me")  # a fresh session for the socket
        with connect(f"ws://127.0.0.1:{self.port}/ws?token={self._staff}") as ws:
            ws.send(json.dumps({"action": "kitchen_loaded"}))
            answer = _next(ws, {"ack", "error"})
        assert answer["action"] == "ack", answer

    def deliver(self, order_id: str, room: str = NEAR_ROOM) -> None:
        """The patient logs in, reads the code on their dashboard, types it; the hands take the tray."""
        self.wait_state("WAITING_DELIVERY")
        status, login = self.call("POST", "/auth?role=patient", form={"room": room, "pin": "0" + room[-3:]})
        assert status == 200, login
        token = login["token"]
        mine = {o["id"]: o for o in self.call("GET", "/orders", token)[1]["orders"]}
        code = mine[order_id]["code"]
        assert re.fullmatch(r"\d{6}", code)
        with connect(f"ws://127.0.0.1:{self.port}/ws?token={token}") as ws:
            for key in [*code, "*"]:
                ws.send(json.dumps({"action": "keypad", "key": key}))
            confirmed = _next(ws, {"delivery_confirmed"})
        assert confirmed["order"]["id"] == order_id

    def stored(self, order_id: str) -> dict[str, Any]:
        return {o["id"]: o for o in self.staff("GET", "/orders")["orders"]}[order_id]


def _next(ws: Any, actions: set[str]) -> dict[str, Any]:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        message = json.loads(ws.recv(timeout=WAIT_S))
        if message["action"] in actions:
            return message
    raise AssertionError(f"no {actions} on the socket")


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    rig = Rig(tmp_path_factory.mktemp("realtime"))
    try:
        yield rig
    finally:
        rig.close()


@pytest.fixture
def idle(rig):
    rig.wait_state("MISSION_IDLE")
    return rig


def test_the_supervisor_tells_systemd_ready_and_feeds_its_watchdog(idle):
    deadline = time.monotonic() + 10
    while b"WATCHDOG=1" not in idle.notify.datagrams and time.monotonic() < deadline:
        time.sleep(0.1)
    first = idle.notify.datagrams[0].split(b"\n")
    assert first[0] == b"READY=1"
    assert b"WATCHDOG=1" in idle.notify.datagrams


def test_brain_and_base_processes_complete_a_delivery(idle):
    started = time.monotonic()
    idle.order("rt-1")
    idle.wait_state("WAITING_LOADING")
    idle.confirm_loaded()
    idle.deliver("rt-1")
    idle.wait_state("MISSION_IDLE")
    took = time.monotonic() - started
    order = idle.stored("rt-1")
    assert order["status"] == "delivered"
    assert (order["loaded_by"], order["opened_by"]) == ("infirmier", f"patient {NEAR_ROOM}")
    status = idle.status()
    assert status["telemetry"]["crc_failures"] == 0
    # on a loaded machine a stalled process may leave a second without telemetry (alerted, then resumed)
    assert all(a["msg"].startswith("no valid telemetry") for a in status["alerts"]), status["alerts"]
    print(f"one delivery to {NEAR_ROOM} over the null-modem: {took:.0f} s wall")


def test_a_hung_brain_is_killed_by_the_watchdog_and_its_successor_resumes(idle):
    before = idle.ready_count()
    idle.order("rt-2")
    idle.wait_state("WAITING_LOADING")
    idle.confirm_loaded()
    idle.wait_state("GOING_TO_ROOM")
    hung = idle.worker_pid(after=before - 1)
    os.kill(hung, signal.SIGSTOP)  # the loop hangs: no more beats
    successor = idle.worker_pid(after=before)
    assert successor != hung
    assert f"panic reset (SIGKILL pid {hung})" in idle.brain_err.read_text()
    resumed = idle.status()
    assert resumed["order"]["id"] == "rt-2"
    assert resumed["state"] in ("GOING_TO_ROOM", "WAITING_DELIVERY")
    idle.deliver("rt-2")
    idle.wait_state("MISSION_IDLE")
    assert idle.stored("rt-2")["status"] == "delivered"
    events = [row["event"] for row in idle.staff("GET", "/audit")["audit"]]
    assert "resumed" in events


def test_a_killed_brain_is_restarted_and_nothing_is_lost(idle):
    before = idle.ready_count()
    idle.order("rt-3")
    idle.order("rt-4")
    idle.wait_state("WAITING_LOADING")
    os.kill(idle.worker_pid(after=before - 1), signal.SIGKILL)
    idle.worker_pid(after=before)
    assert "exited with status -9" in idle.brain_err.read_text()
    resumed = idle.wait_state("WAITING_LOADING")
    assert resumed["order"]["id"] == "rt-3"
    assert [o["id"] for o in resumed["queue"]] == ["rt-4"]
    assert idle.stored("rt-3")["status"] == "active"
    for order_id in ("rt-4", "rt-3"):
        assert idle.staff("DELETE", f"/orders/{order_id}")["ok"]
    idle.wait_state("MISSION_IDLE")
    assert {idle.stored(o)["status"] for o in ("rt-3", "rt-4")} == {"cancelled"}


def _heartbeats_arrive(link: Any, seconds: float = 20.0) -> bool:
    """Play the base on `link` (telemetry at 20 Hz) until the brain's commands come back."""
    decoder: Decoder[Command] = Decoder(Command)
    packet = Telemetry(200, 200, 200, 200, 0, 0, 0, 0, 100).to_bytes()
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        link.write(packet)
        time.sleep(0.05)
        if decoder.feed(link.read()):
            return True
    return False


def test_a_serial_line_that_fails_is_reopened_and_the_brain_never_stops(tmp_path):
    port = _free_port()
    first, first_path = pty_pair()
    cable = tmp_path / "ttyBASE"  # the name the brain knows; the device behind it changes
    cable.symlink_to(first_path)
    err = tmp_path / "brain.err"
    brain = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "brain", "--serial", str(cable), "--port", str(port),
         "--data", str(tmp_path / "data"), "--no-supervisor"],
        stdout=subprocess.DEVNULL, stderr=err.open("w"),
    )
    second = None
    try:
        assert _heartbeats_arrive(first), err.read_text()
        first.close()  # the cable is pulled: the device vanishes
        deadline = time.monotonic() + WAIT_S
        while "reopening" not in err.read_text():
            assert time.monotonic() < deadline and brain.poll() is None, err.read_text()
            time.sleep(0.1)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=10) as answer:
            assert json.loads(answer.read())["ok"]  # the dashboard is still served
        second, second_path = pty_pair()  # plugged in again
        cable.unlink()
        cable.symlink_to(second_path)
        assert _heartbeats_arrive(second), err.read_text()
        assert f"serial port {cable} is back" in err.read_text()
        assert brain.poll() is None
    finally:
        brain.send_signal(signal.SIGINT)
        brain.wait(timeout=15)
        for link in (first, second):
            if link is not None:
                link.close()
