"""Waiting until the dashboard really serves, so that its URL is printed only once it answers.

uvicorn's `started` means the socket is listening, not that a request gets an answer: the event
loop may still be busy. `until_serving` waits for `started`, then sends `GET /health` to the
bound port over a real socket (from the same loop, so the answer proves the loop is free) and
returns the port once any HTTP answer comes back:

    port = await until_serving(server, tasks, https=tls is not None)
    if port is not None:
        print(f"dashboard on http://127.0.0.1:{port}/")

`collector_paused` keeps Python's garbage collector off while a server starts: its imports and
its app are objects that live for good, which each full collection would walk again for nothing
(about a tenth of a warm start's CPU). Once it serves, one collection, then `gc.freeze()`:

    with collector_paused() as served:
        ...build, serve; once it answers: served()
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import ssl
from collections.abc import Callable, Iterable, Iterator
from typing import Any

_ANY_ADDRESS = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}
_POLL_S = 0.02


async def until_serving(server: Any, tasks: Iterable[asyncio.Future[Any]], *, https: bool = False,
                        path: str = "/health") -> int | None:
    """The bound port once `server` (a `uvicorn.Server`) answers `GET path`; None if a task ends first.

    `tasks` are what runs beside the server (the server's own `serve()` among them): one that
    ends (a port that cannot be bound, a crash) means it never will serve.
    """
    tasks = list(tasks)
    while not server.started:
        if any(task.done() for task in tasks):
            return None
        await asyncio.sleep(_POLL_S)
    host, port = server.servers[0].sockets[0].getsockname()[:2]
    host = _ANY_ADDRESS.get(host, host)
    while not await _answers(host, port, path, https):
        if any(task.done() for task in tasks):
            return None
        await asyncio.sleep(_POLL_S)
    return int(port)


async def _answers(host: str, port: int, path: str, https: bool) -> bool:
    """Whether an HTTP request to host:port gets an HTTP status line back (any status)."""
    context = None
    if https:  # our own certificate, maybe self-signed: only whether it answers matters here
        context = ssl.create_default_context()
        context.check_hostname = False
        context.verify_mode = ssl.CERT_NONE
    try:
        reader, writer = await asyncio.open_connection(host, port, ssl=context)
    except OSError:
        return False
    name = f"[{host}]" if ":" in host else host
    try:
        writer.write(f"GET {path} HTTP/1.1\r\nHost: {name}:{port}\r\nConnection: close\r\n\r\n".encode())
        await writer.drain()
        line = await reader.readline()
        return line.startswith(b"HTTP/")
    except (OSError, ssl.SSLError):
        return False
    finally:
        writer.close()


@contextlib.contextmanager
def collector_paused() -> Iterator[Callable[[], None]]:
    """The garbage collector off until the `served()` it yields is called, or the block ends.

    `served()` collects once, freezes what start-up built (no later full collection walks it
    again) and turns the collector back on; it does nothing the second time.
    """
    enabled = gc.isenabled()
    paused = True
    gc.disable()

    def served() -> None:
        nonlocal paused
        if paused:
            paused = False
            gc.collect()
            gc.freeze()
            if enabled:
                gc.enable()

    try:
        yield served
    finally:
        if enabled:
            gc.enable()
