"""The run tests' rigs and a real server: one API call (status, JSON answer), and waiting on /status."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rdbot.run.apicall import api_call

__all__ = ["api_call", "wait_for"]


def wait_for(status: Callable[[], dict[str, Any]], check: Callable[[dict[str, Any]], bool], what: str,
             seconds: float, logs: Callable[[], str]) -> dict[str, Any]:
    """Poll `status()` until `check` holds, and return it; else fail naming `what`, the last one, `logs()`."""
    deadline = time.monotonic() + seconds
    while True:
        last = status()
        if check(last):
            return last
        if time.monotonic() >= deadline:
            raise AssertionError(f"waited {seconds:.0f} s for {what}; last /status: {last}\n{logs()}")
        time.sleep(0.2)
