"""Limits at the web's edge: failed log-ins and camera tokens, secrets hashed at once, request body sizes.

Every log-in attempt is counted before its secret is hashed (the limiter's `reserve`) and the
count taken back when it succeeds, so a burst of parallel guesses is counted as it arrives. At
most `HASH_SLOTS` scrypt hashes run at once (each holds ~32 MB): an attempt beyond them is
answered 503 at once, not queued, so no burst can grow the server's memory. Every request body
is at most `JSON_BODY_LIMIT` bytes (16 KB), 413 beyond, unless its route allows more with
FastAPI's own per-route limit, e.g. `@app.post("/camera/frame", max_body_size=5 * 2**20)`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from fastapi import Request as HttpRequest
from fastapi.concurrency import run_in_threadpool

from rdbot.web.problems import ApiError

if TYPE_CHECKING:
    from rdbot.web.context import WebContext

HASH_SLOTS = 2
"""scrypt hashes running at once (the robot computer has 2 cores; each hash holds ~32 MB)."""
JSON_BODY_LIMIT = 16 * 1024
"""The largest request body, in bytes, of a route that allows no more (JSON bodies, log-in forms)."""


def client_key(request: HttpRequest) -> str:
    """The limiter's key for the client's address."""
    return "client:" + (request.client.host if request.client else "unknown")


def camera_key(request: HttpRequest) -> str:
    """The limiter's key for the camera tokens tried from the client's address."""
    return "camera:" + (request.client.host if request.client else "unknown")


def rate_check(ctx: WebContext, keys: list[str]) -> None:
    """Raise 429 with Retry-After if any of `keys` has failed too often lately."""
    _refuse_if_waiting(ctx.limiter.retry_after(keys, ctx.clock()))


async def checked_secret(
    ctx: WebContext, keys: list[str], account_key: str,
    verify: Callable[[str, str], bool], name: str, secret: str,
) -> bool:
    """`verify(name, secret)` (a scrypt hash, in a worker thread), counted against `keys` before it runs.

    Raises 429 when a key has failed too often (nothing hashed), 503 when all hash slots are busy.
    A right secret takes its count back and clears `account_key`'s failures (not the client's).
    """
    at = ctx.clock()
    _refuse_if_waiting(ctx.limiter.reserve(keys, at))
    if ctx.hash_slots.locked():
        ctx.limiter.release(keys, at)
        raise ApiError(503, "busy checking other log-ins: try again in 1 s", headers={"Retry-After": "1"})
    async with ctx.hash_slots:
        # scrypt takes 0.1-0.3 s: off the event loop, which also carries the robot's serial line
        ok = await run_in_threadpool(verify, name, secret)
    if ok:
        ctx.limiter.release(keys, at)
        ctx.limiter.succeeded(account_key)
    return ok


def _refuse_if_waiting(wait: float | None) -> None:
    if wait is not None:
        seconds = max(1, math.ceil(wait))
        raise ApiError(429, f"too many failed log-ins: try again in {seconds} s",
                       headers={"Retry-After": str(seconds)})

