"""Rate limiting at the web's edge: failed log-ins and camera tokens counted per client and per account."""

from __future__ import annotations

import math

from fastapi import Request as HttpRequest

from rdbot.web.context import WebContext
from rdbot.web.problems import ApiError


def client_key(request: HttpRequest) -> str:
    """The limiter's key for the client's address."""
    return "client:" + (request.client.host if request.client else "unknown")


def rate_check(ctx: WebContext, keys: list[str]) -> None:
    """Raise 429 with Retry-After if any of `keys` has failed too often lately."""
    wait = ctx.limiter.retry_after(keys, ctx.clock())
    if wait is not None:
        seconds = max(1, math.ceil(wait))
        raise ApiError(429, f"too many failed log-ins: try again in {seconds} s",
                       headers={"Retry-After": str(seconds)})


def record_attempt(ctx: WebContext, keys: list[str], account_key: str, ok: bool) -> None:
    """Count a log-in's outcome: a success clears the account's failures, a failure counts on every key."""
    if ok:
        ctx.limiter.succeeded(account_key)
    else:
        ctx.limiter.failed(keys, ctx.clock())
