"""Web benchmark: pose fan-out latency to 50 WebSocket clients at 10 Hz, and /status requests per second.

    python bench/web.py [--clients 50] [--seconds 10] [--connections 8]

Each server is a real uvicorn on 127.0.0.1 in this process; the clients run in a child process
(the machine's other core). Latency is from the moment the brain's message is handed to the web
app (`RobotService` listener call, stamped with the system-wide monotonic clock) to its arrival
at each client, parsed. Peers measured in the same run: the `websockets` library's own
`broadcast` (the floor for any app on this server stack) and a bare Starlette JSON route.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import uvicorn
import websockets
from starlette.applications import Starlette
from starlette.responses import JSONResponse
from starlette.routing import Route
from websockets.asyncio.server import broadcast, serve

import baseline
from rdbot.geometry import Detection
from rdbot.vocab import Message
from rdbot.web.accounts import ScryptParams, open_accounts
from rdbot.web.app import create_app
from rdbot.web.service import MarkerInfo, RoomInfo, SiteMap, SubmitResult

POSE_HZ = 10.0

SNAPSHOT: dict[str, Any] = {
    "state": "GOING_TO_ROOM", "x": 7.42, "y": 21.9, "angle": 91.0,
    "sensors": {"left": 61, "right": 74, "front": 200, "back": 155}, "button": 1, "battery": 83,
    "hatch": "locked", "order": {"id": "o-1", "room": "F-024", "status": "loaded"}, "room": "F-024",
    "eta_s": 31.5, "queue": [{"id": "o-2", "room": "F-032", "status": "queued"}],
    "path": [[7.4 + 0.2 * i, 21.9] for i in range(40)], "uncertainty_m": 0.12,
}


class PoseService:
    """A RobotService whose only event is the pose, emitted by `emit` (the brain's 10 Hz pushes)."""

    def __init__(self) -> None:
        walls = np.zeros((100, 100), dtype=bool)
        self._site = SiteMap("bench", 0.1, walls, [MarkerInfo(29, 5.0, 5.0, 0.0, "Kitchen")],
                             [RoomInfo("F-024", 29)], 29)
        self._listeners: list[Callable[[Message], None]] = []

    simulation = False

    @property
    def site_map(self) -> SiteMap:
        return self._site

    def snapshot(self) -> dict[str, Any]:
        return dict(SNAPSHOT)

    async def submit(self, request) -> SubmitResult:
        return SubmitResult(False, "the benchmark takes no orders")

    async def detection(self, detection: Detection) -> SubmitResult:
        return SubmitResult(False, "the benchmark has no markers")

    def orders(self, room: str | None = None) -> list[dict[str, Any]]:
        return []

    def audit(self, limit: int) -> list[dict[str, Any]]:
        return []

    def subscribe(self, listener: Callable[[Message], None]) -> Callable[[], None]:
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener)

    def emit(self) -> None:
        message = Message("robot_pos", {"x": 7.42, "y": 21.9, "angle": 91.0, "sent_at": time.monotonic()})
        for listener in self._listeners:
            listener(message)


# ---- servers, in a thread of this process -------------------------------------------------------


class Server:
    """A server on 127.0.0.1 (a free port) in a thread; `run(stop, bound)` serves until `stop` is set.

    The server binds its own port (0: any free one) and reports it with `bound(port)`: sockets
    handed to uvicorn ready-made lose TCP_NODELAY and every response waits for a delayed ACK.
    """

    def __init__(self, run: Callable[[asyncio.Event, Callable[[int], None]], Any]):
        self.port = 0
        self._run = run
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._thread = threading.Thread(target=asyncio.run, args=(self._main(),), daemon=True)
        self._ready = threading.Event()

    async def _main(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        await self._run(self._stop, self._bound)

    def _bound(self, port: int) -> None:
        self.port = port
        self._ready.set()

    def __enter__(self) -> Server:
        self._thread.start()
        if not self._ready.wait(timeout=20):
            raise RuntimeError("the server did not start")
        return self

    def __exit__(self, *exc: object) -> None:
        self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout=10)


async def _ticking(emit: Callable[[], None]) -> None:
    period = 1.0 / POSE_HZ
    next_at = time.monotonic()
    while True:
        next_at += period
        await asyncio.sleep(max(0.0, next_at - time.monotonic()))
        emit()


async def _uvicorn(
    app, stop: asyncio.Event, bound: Callable[[int], None], ticker: Callable[[], None] | None
) -> None:
    config = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="error", ws="websockets-sansio")
    server = uvicorn.Server(config)
    serving = asyncio.create_task(server.serve())
    while not server.started:
        await asyncio.sleep(0.02)
    bound(server.servers[0].sockets[0].getsockname()[1])
    ticking = asyncio.create_task(_ticking(ticker)) if ticker else None
    await stop.wait()
    if ticking:
        ticking.cancel()
    server.should_exit = True
    await serving


def rd_app_server(service: PoseService, app, with_poses: bool) -> Callable[..., Any]:
    return lambda stop, bound: _uvicorn(app, stop, bound, service.emit if with_poses else None)


async def websockets_peer(stop: asyncio.Event, bound: Callable[[int], None]) -> None:
    async def handler(connection) -> None:
        await connection.wait_closed()

    async with serve(handler, "127.0.0.1", 0) as server:
        def emit() -> None:
            frame = json.dumps({"x": 7.42, "y": 21.9, "angle": 91.0, "sent_at": time.monotonic(),
                                "action": "robot_pos"})
            broadcast(server.connections, frame)

        bound(next(iter(server.sockets)).getsockname()[1])
        ticking = asyncio.create_task(_ticking(emit))
        await stop.wait()
        ticking.cancel()


async def starlette_peer(stop: asyncio.Event, bound: Callable[[int], None]) -> None:
    async def status(_request) -> JSONResponse:
        return JSONResponse({"ok": True, **SNAPSHOT})

    await _uvicorn(Starlette(routes=[Route("/status", status)]), stop, bound, None)


# ---- clients, in a child process ----------------------------------------------------------------


def _ws_clients(url: str, clients: int, seconds: float, out) -> None:
    async def one(latencies: list[float]) -> None:
        async with websockets.connect(url, max_queue=None) as ws:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    frame = await asyncio.wait_for(ws.recv(), timeout=end - time.monotonic())
                except TimeoutError:
                    return
                arrived = time.monotonic()
                message = json.loads(frame)
                if message.get("action") == "robot_pos":
                    latencies.append(arrived - message["sent_at"])

    async def main() -> list[float]:
        latencies: list[float] = []
        await asyncio.gather(*(one(latencies) for _ in range(clients)))
        return latencies

    out.put(asyncio.run(main()))


def _http_clients(port: int, path: str, token: str | None, connections: int, seconds: float, out) -> None:
    auth = f"Authorization: Bearer {token}\r\n" if token else ""
    request = f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n{auth}\r\n".encode()

    async def one() -> int:
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        done = 0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            writer.write(request)
            head = await reader.readuntil(b"\r\n\r\n")
            assert head.startswith(b"HTTP/1.1 200"), head[:60]
            length = next(int(line.split(b":")[1]) for line in head.split(b"\r\n")
                          if line.lower().startswith(b"content-length:"))
            await reader.readexactly(length)
            done += 1
        writer.close()
        return done

    async def main() -> int:
        return sum(await asyncio.gather(*(one() for _ in range(connections))))

    out.put(asyncio.run(main()) / seconds)


def in_child(target, *args) -> Any:
    context = multiprocessing.get_context("spawn")
    out = context.Queue()
    child = context.Process(target=target, args=(*args, out))
    child.start()
    result = out.get()
    child.join()
    return result


# ---- the run ------------------------------------------------------------------------------------


def staff_token(port: int) -> str:
    import http.client

    connection = http.client.HTTPConnection("127.0.0.1", port)
    connection.request("POST", "/auth?role=staff", body="user=admin&pass=robot2024",
                       headers={"Content-Type": "application/x-www-form-urlencoded"})
    return json.loads(connection.getresponse().read())["token"]


def latency_row(name: str, latencies: list[float], clients: int, seconds: float) -> str:
    ms = np.array(latencies) * 1000
    expected = int(clients * seconds * POSE_HZ)
    return (f"{name:<34} {np.percentile(ms, 50):8.2f} {np.percentile(ms, 99):8.2f} {ms.max():8.2f}"
            f" {len(ms):>7} / ~{expected}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--connections", type=int, default=8)
    args = parser.parse_args()
    data = Path(tempfile.mkdtemp(prefix="rdbot-bench-web-"))
    accounts = open_accounts(data, ["F-024"], ScryptParams())

    print(f"WebSocket pose fan-out: {args.clients} clients, {POSE_HZ:g} Hz, {args.seconds:g} s each")
    print(f"{'server':<34} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8} {'frames':>17}")
    service = PoseService()
    app = create_app(service, accounts, status_period_s=3600.0)
    with Server(rd_app_server(service, app, with_poses=True)) as rd:
        token = staff_token(rd.port)
        url = f"ws://127.0.0.1:{rd.port}/ws?token={token}"
        ours = in_child(_ws_clients, url, args.clients, args.seconds)
    print(latency_row("R.D /ws (auth, role filter, hub)", ours, args.clients, args.seconds))
    with Server(websockets_peer) as peer:
        theirs = in_child(_ws_clients, f"ws://127.0.0.1:{peer.port}/", args.clients, args.seconds)
    print(latency_row("peer: websockets broadcast()", theirs, args.clients, args.seconds))

    seconds = max(2.0, args.seconds / 2)
    print(f"\n/status, {args.connections} keep-alive connections, {seconds:g} s")
    service = PoseService()
    app = create_app(service, accounts, status_period_s=3600.0)
    with Server(rd_app_server(service, app, with_poses=False)) as rd:
        token = staff_token(rd.port)
        ours_rps = in_child(_http_clients, rd.port, "/status", token, args.connections, seconds)
    with Server(starlette_peer) as peer:
        peer_rps = in_child(_http_clients, peer.port, "/status", None, args.connections, seconds)
    print(f"{'R.D GET /status (bearer, staff view)':<40} {ours_rps:10.0f} req/s")
    print(f"{'peer: bare Starlette JSON route':<40} {peer_rps:10.0f} req/s")
    print(f"ratio R.D / peer: {ours_rps / peer_rps:.2f}")
    ratio = statistics.median(ours) / statistics.median(theirs)
    print(f"median latency R.D / peer: {ratio:.2f}")


if __name__ == "__main__":
    baseline.main_or_compare(main)
