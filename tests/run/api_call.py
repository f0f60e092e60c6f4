"""The run tests' rigs and a real server: one API call (status, JSON answer), and waiting on /status."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Callable
from typing import Any


def api_call(url: str, method: str, path: str, token: str | None = None, *,
             form: dict[str, str] | None = None, body: dict[str, Any] | None = None,
             timeout: float = 30) -> tuple[int, dict[str, Any]]:
    """`method path` at `url` (a Bearer `token`, a form or a JSON body); a 4xx/5xx is returned, not raised."""
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    data = None
    if form is not None:
        data = urllib.parse.urlencode(form).encode()
        headers["Content-Type"] = "application/x-www-form-urlencoded"
    if body is not None:
        data, headers["Content-Type"] = json.dumps(body).encode(), "application/json"
    request = urllib.request.Request(url + path, data=data, headers=headers, method=method)
    try:
        with urllib.request.urlopen(request, timeout=timeout) as answer:
            return answer.status, json.loads(answer.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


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
