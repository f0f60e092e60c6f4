"""One dashboard API call over real HTTP, as the run tests' rigs make them: the status and the JSON answer."""

from __future__ import annotations

import json
import urllib.error
import urllib.parse
import urllib.request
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
