"""Start-up: the dashboard's URL is printed only once its port answers, and a first start says it compiles.

One test runs `until_serving` against a real uvicorn server on a real socket whose /health is held
back: it must not return until an answer came. One starts `rdbot sim` as a newcomer does, with an
empty numba cache: when its URL line is read, /health answers on that port, and it says once that
it is compiling while it serves.
"""

from __future__ import annotations

import asyncio
import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import uvicorn

from rdbot.web.ready import until_serving

WAIT_S = 180.0  # a hang guard, not a timing check


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_until_serving_waits_for_an_answer_not_for_the_listening_socket():
    released = asyncio.Event()
    asked: list[str] = []

    async def app(scope, receive, send):  # an ASGI app whose /health answers only once released
        if scope["type"] != "http":
            return
        asked.append(scope["path"])
        await released.wait()
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"{}"})

    async def scenario() -> tuple[int | None, int, bool]:
        config = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", lifespan="off")
        server = uvicorn.Server(config)
        serving = asyncio.create_task(server.serve())
        waiting = asyncio.create_task(until_serving(server, [serving]))
        while not asked and not waiting.done():  # listening, the request in, its answer held back
            await asyncio.sleep(0.01)
        early = waiting.done()
        released.set()
        port = await waiting
        bound = server.servers[0].sockets[0].getsockname()[1]
        server.should_exit = True
        await serving
        return port, bound, early

    port, bound, early = asyncio.run(scenario())
    assert not early and port == bound
    assert asked[:1] == ["/health"]


def test_a_first_rdbot_sim_prints_its_url_once_it_answers_and_says_it_compiles(tmp_path: Path):
    port = _free_port()
    cache = tmp_path / "numba"
    cache.mkdir()
    process = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "sim", "--port", str(port), "--data", str(tmp_path / "data")],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env={**os.environ, "NUMBA_CACHE_DIR": str(cache)},
    )
    lines: list[str] = []
    try:
        deadline = time.monotonic() + WAIT_S
        answer = None
        while time.monotonic() < deadline:
            line = process.stdout.readline()
            assert line, "".join(lines)
            lines.append(line)
            if f"http://127.0.0.1:{port}/" in line and answer is None:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=WAIT_S) as reply:
                    answer = reply.status
            if line.startswith("first start:"):
                break
        assert answer == 200, "".join(lines)
        assert any("compiling the simulator" in line for line in lines), "".join(lines)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=WAIT_S) as reply:
            assert reply.status == 200  # it serves while it compiles
    finally:
        process.terminate()
        process.wait(timeout=60)
