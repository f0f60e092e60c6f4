"""One call to the brain's HTTP API as a client makes it (the soak's ward, the run tests' rigs)."""

from __future__ import annotations

import json
import urllib.error
import urllib.parse
import urllib.request
from typing import Any


def api_call(url: str, method: str, path: str, token: str | None = None, *,
             form: dict[str, str] | None = None, body: dict[str, Any] | None = None,
             timeout: float = 30) -> tuple[int, dict[str, Any]]:
    """`method path` at `url` (a Bearer `token`, a form or a JSON body): the status and the JSON answer.

    A 4xx/5xx is returned, not raised; OSError when nothing answers."""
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
        return exc.code, json.loads(exc.read() or b"{}")
