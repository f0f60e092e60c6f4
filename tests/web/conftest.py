"""Fixtures for the web tests: a small RobotService over the real MissionMachine, the app, a browser.

`WardService` plays the robot for the fast TestClient tests: the real mission state machine
decides (orders, queue, codes, keypad, refusals, audit), a straight-line mover drives on command
(`advance`), and scripted hands load and take the tray. The browser tests run the real thing:
`LiveSim`, the issue-6 Simulation of floor-f behind a real uvicorn.
"""

from __future__ import annotations

import asyncio
import http.client
import math
import os
import shutil
import threading
import time
import urllib.parse
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import uvicorn
from fastapi.testclient import TestClient

from rdbot.geometry import Detection
from rdbot.mission import MissionMachine, Outcome
from rdbot.protocol import Action
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.run.simserve import pace
from rdbot.sites import demo_site
from rdbot.vocab import Message, Request
from rdbot.web.accounts import ScryptParams, open_accounts
from rdbot.web.app import create_app
from rdbot.web.service import MarkerInfo, RoomInfo, SiteMap, SubmitResult
from rdbot.web.serving import LOCAL, Exposure, server_config

ARTIFACTS = Path(__file__).resolve().parents[2] / "artifacts" / "web"
FAST_KDF = ScryptParams(n=2**10, r=8, p=1)  # tests only: the default costs 0.1 s per log-in
SPEED_M_S = 1.0
ROOMS = {"F-024": 24, "F-032": 32, "F-041": 41}
TEST_HOSTS = ["testserver"]  # the Host Starlette's TestClient sends: the apps it tests must answer it


def ward_map() -> SiteMap:
    """A 24 m x 14 m ward: a corridor along y = 7 m, the kitchen west, three rooms on its sides."""
    mpp = 0.05
    walls = np.zeros((280, 480), dtype=bool)
    walls[[0, -1], :] = True
    walls[:, [0, -1]] = True
    walls[120, :] = walls[160, :] = True  # the corridor's walls, with doors
    for door_x in (4.0, 8.0, 14.0, 20.0):
        col = int(door_x / mpp)
        walls[120, col - 12 : col + 12] = False
        walls[160, col - 12 : col + 12] = False
    for wall_x in (6.0, 11.0, 17.0):
        walls[:120, int(wall_x / mpp)] = True
        walls[160:, int(wall_x / mpp)] = True
    markers = [
        MarkerInfo(29, 4.0, 7.0, -math.pi / 2, "Kitchen / home base"),
        MarkerInfo(24, 8.0, 7.0, -math.pi / 2, "Room F-024"),
        MarkerInfo(32, 14.0, 7.0, math.pi / 2, "Room F-032"),
        MarkerInfo(41, 20.0, 7.0, -math.pi / 2, "Room F-041"),
        MarkerInfo(201, 11.0, 7.0, 0.0, "Corridor"),
    ]
    rooms = [RoomInfo(name, marker) for name, marker in ROOMS.items()]
    return SiteMap("ward", mpp, walls, markers, rooms, kitchen_marker=29)


class WardService:
    """A RobotService for the web tests: the real MissionMachine driven by `advance(seconds)`."""

    def __init__(self, simulation: bool = True):
        self._simulation = simulation
        self._site = ward_map()
        self._markers = {m.id: m for m in self._site.markers}
        self.machine = MissionMachine(ROOMS)
        self.now = 0.0
        self.x, self.y, self.theta = 4.0, 7.0, 0.0
        self.hatch = "locked"
        self.tray = False
        self.battery = 90
        self.rows: dict[str, dict[str, Any]] = {}
        self.audit_rows: list[dict[str, Any]] = []
        self.submitted: list[Request] = []
        self.frames: list[tuple[bytes, str, list[int]]] = []  # what POST /camera/frame told `frame`
        self._listeners: list[Callable[[Message], None]] = []
        self._apply(self.machine.tray(False, self.now) + self.machine.battery(self.battery, self.now))

    # ---- RobotService
    @property
    def simulation(self) -> bool:
        return self._simulation

    @property
    def site_map(self) -> SiteMap:
        return self._site

    def snapshot(self) -> Mapping[str, Any]:
        status = self.machine.status()
        current = self.machine.current_order
        goal = self._goal()
        distance = math.hypot(goal[0] - self.x, goal[1] - self.y) if goal else None
        snap = {
            "state": status["state"],
            "x": self.x,
            "y": self.y,
            "angle": math.degrees(self.theta),
            "sensors": {"left": 90, "right": 90, "front": 200, "back": 200},
            "button": int(self.tray),
            "battery": self.battery,
            "hatch": self.hatch,
            "order": self._summary(current.id) if current else None,
            "room": current.room if current else None,
            "eta_s": None if distance is None else distance / SPEED_M_S,
            "queue": [self._summary(o.id) for o in self.machine.queue],
            "path": [[self.x, self.y], list(goal)] if goal else [],
        }
        if self._simulation:
            snap["sim"] = {
                "truth": {"x": self.x, "y": self.y, "angle": math.degrees(self.theta)},
                "people": [{"x": 16.0, "y": 7.3}],
            }
        return snap

    async def submit(self, request: Request) -> SubmitResult:
        self.submitted.append(request)
        outcome = self.machine.request(request, self.now)
        self._apply(outcome)
        if outcome.error:
            return SubmitResult(False, outcome.error)
        data: dict[str, Any] = {}
        if request.action == "new_order":
            data["order"] = self._summary(request.fields["order"]["id"])
        return SubmitResult(True, None, data)

    async def detection(self, detection: Detection) -> SubmitResult:
        marker = self._markers.get(detection.marker_id)
        if marker is None:
            return SubmitResult(False, f"unknown marker {detection.marker_id}: not in this site's registry")
        self.x, self.y = marker.x, marker.y
        self._publish(Message("robot_pos", self._pos(), room=self._room()))
        self._apply(self.machine.arrived(marker.id, self.now))
        return SubmitResult(True, None, {"marker": marker.id, "x": self.x, "y": self.y})

    def frame(self, picture: bytes, kind: str, sightings: Sequence[Any]) -> None:
        self.frames.append((picture, kind, [s.marker_id for s in sightings]))

    def orders(self, room: str | None = None) -> Sequence[Mapping[str, Any]]:
        rows = [r for r in reversed(self.rows.values()) if room is None or r["room"] == room]
        return rows

    def audit(self, limit: int) -> Sequence[Mapping[str, Any]]:
        return list(reversed(self.audit_rows))[:limit]

    def subscribe(self, listener: Callable[[Message], None]) -> Callable[[], None]:
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener)

    # ---- the ward moves on
    def advance(self, seconds: float, step: float = 0.1) -> None:
        """Let `seconds` of ward time pass: the robot drives, people load and take the tray."""
        for _ in range(max(1, round(seconds / step))):
            self.now += step
            self._apply(self.machine.tick(self.now))
            self._drive(step)
            self._people()

    def _drive(self, dt: float) -> None:
        goal = self._goal()
        if goal is None:
            return
        dx, dy = goal[0] - self.x, goal[1] - self.y
        distance = math.hypot(dx, dy)
        if distance < 1e-6:
            self._apply(self.machine.arrived(self.machine.destination, self.now))
            return
        self.theta = math.atan2(dy, dx)
        travel = min(distance, SPEED_M_S * dt)
        self.x += travel * dx / distance
        self.y += travel * dy / distance
        self._publish(Message("robot_pos", self._pos(), room=self._room()))

    def _people(self) -> None:
        state = str(self.machine.state)
        if state == "WAITING_LOADING" and not self.tray:
            self.tray = True  # the kitchen puts the tray on; staff still confirm "Loaded"
            self._apply(self.machine.tray(True, self.now))
        if state == "WAITING_DELIVERY" and self.hatch == "open":
            self.tray = False  # the patient takes the tray: the base reports event 2
            self._apply(self.machine.tray(False, self.now) + self.machine.hatch_opened(self.now))

    def _summary(self, order_id: str) -> dict[str, Any]:
        return {k: v for k, v in self.rows[order_id].items() if k != "code"}  # as the brain: no codes

    def _goal(self) -> tuple[float, float] | None:
        target = self.machine.destination
        return None if target is None else (self._markers[target].x, self._markers[target].y)

    def _room(self) -> str | None:
        current = self.machine.current_order
        return current.room if current else None

    def _pos(self) -> dict[str, Any]:
        pos = {"x": self.x, "y": self.y, "angle": math.degrees(self.theta)}
        return {**pos, "truth": pos} if self._simulation else pos

    def _apply(self, outcome: Outcome) -> None:
        for record in outcome.records:
            if record.kind == "order":
                self.rows[record.data["id"]] = {**record.data, "updated_at": record.at}
            elif record.kind == "audit":
                self.audit_rows.append({**record.data, "at": record.at})
        for command in outcome.base_commands:
            if command.action is Action.OPEN_SERVO:
                self.hatch = "open"
            elif command.action is Action.CLOSE_SERVO:
                self.hatch = "locked"
        for message in outcome.messages:
            self._publish(message)

    def _publish(self, message: Message) -> None:
        for listener in list(self._listeners):
            listener(message)


class Clock:
    """A hand-turned monotonic clock for sessions and the log-in limiter."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def service() -> WardService:
    return WardService()


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def accounts(tmp_path: Path):
    return open_accounts(tmp_path, ROOMS, FAST_KDF)


@pytest.fixture
def client(service: WardService, accounts, clock: Clock) -> Iterator[TestClient]:
    app = create_app(service, accounts, clock=clock, status_period_s=3600.0, allowed_hosts=TEST_HOSTS)
    with TestClient(app) as test_client:
        yield test_client


def login(client: TestClient, role: str = "staff", **fields: str) -> str:
    """Log in (defaults: admin/robot2024) and return the token; the cookie is kept by the client."""
    if not fields:
        fields = (
            {"user": "admin", "pass": "robot2024"} if role == "staff" else {"room": "F-024", "pin": "0024"}
        )
    response = client.post(f"/auth?role={role}", data=fields)
    assert response.status_code == 200, response.text
    return response.json()["token"]


# ---- a real server and a real browser -----------------------------------------------------------

CHROME_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    if not shutil.which(CHROMIUM):
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium, or set CHROMIUM)")
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "args": CHROME_ARGS}


class RealServer:
    """`app` on a real uvicorn at 127.0.0.1 in a thread, with `beside` (a coroutine) running on its loop.

    The server is configured as `rdbot sim` configures it (`server_config`), for `exposure`.

    uvicorn binds its own free port (port 0): a socket handed to it ready-made loses TCP_NODELAY.
    """

    def __init__(self, app: Any, beside: Callable[[], Any] | None = None, exposure: Exposure = LOCAL):
        self._server = uvicorn.Server(server_config(app, "127.0.0.1", 0, exposure, ws="websockets-sansio"))
        self._beside = beside
        self._thread = threading.Thread(target=asyncio.run, args=(self._main(),), daemon=True)
        self.port = 0
        self.url = ""

    async def _main(self) -> None:
        beside = asyncio.create_task(self._beside()) if self._beside else None
        try:
            await self._server.serve()
        finally:
            if beside is not None:
                beside.cancel()

    def __enter__(self) -> RealServer:
        self._thread.start()
        deadline = time.monotonic() + 30
        while not self._server.started:
            assert time.monotonic() < deadline, "uvicorn did not start"
            time.sleep(0.02)
        self.port = self._server.servers[0].sockets[0].getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=10)


def request(
    port: int, method: str, path: str, *, form: dict[str, str] | None = None, body: bytes | None = None,
    source: str = "127.0.0.1", headers: dict[str, str] | None = None,
) -> tuple[int, str]:
    """One request from `source` (a form, or raw `body`) to 127.0.0.1:`port`; the status and the body."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60, source_address=(source, 0))
    try:
        body = urllib.parse.urlencode(form).encode() if form is not None else body
        sent = {"Content-Type": "application/x-www-form-urlencoded"} if form is not None else {}
        connection.request(method, path, body=body, headers={**sent, **(headers or {})})
        response = connection.getresponse()
        return response.status, response.read().decode()
    finally:
        connection.close()


class LiveSim:
    """`rdbot sim` in a thread: the issue-6 lock-step Simulation (world, base, brain, store) paced
    `speed` times faster than the wall clock, and the app on a real uvicorn at 127.0.0.1."""

    def __init__(self, data_dir: Path, speed: float, options: SimOptions | None = None):
        self.site = demo_site()
        self.sim = Simulation(
            self.site, data_dir / "rdbot.sqlite", options or SimOptions(seed=7, people=2, scripted=False)
        )
        app = create_app(
            self.sim.service, open_accounts(data_dir, self.site.rooms, FAST_KDF), status_period_s=0.5
        )
        self._server = RealServer(app, beside=lambda: pace(self.sim, speed))
        self.url = ""

    def order_row(self, room: str) -> dict[str, Any]:
        """The newest order of `room`, as the store holds it (code included while open)."""
        return dict(self.sim.service.orders(room)[0])

    def __enter__(self) -> LiveSim:
        self.url = self._server.__enter__().url
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.__exit__(*exc)
        self.sim.close()


@pytest.fixture
def live_sim(tmp_path: Path) -> Iterator[LiveSim]:
    with LiveSim(tmp_path, speed=10.0) as running:
        yield running


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
