"""Problem responses: every error is `{"ok": false, "msg": "..."}` with a 4xx status, in the schema too."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi import Request as HttpRequest
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.middleware.body_limit import MAX_BODY_SIZE_SCOPE_KEY
from starlette.routing import Match
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from rdbot.web.commands import CommandError


class Problem(BaseModel):
    """Every error body."""

    ok: bool = False
    msg: str


class ApiError(Exception):
    """Raised by a route: answered as a Problem with `status` (and `headers`, e.g. Retry-After)."""

    def __init__(self, status: int, msg: str, headers: dict[str, str] | None = None):
        super().__init__(msg)
        self.status, self.msg, self.headers = status, msg, headers


PROBLEMS: dict[int | str, dict[str, Any]] = {
    code: {"model": Problem} for code in (400, 401, 403, 404, 409, 413, 429)
}
"""The error answers a route documents (`responses=PROBLEMS`)."""


def problem(status: int, msg: str, headers: dict[str, str] | None = None) -> JSONResponse:
    """A Problem response."""
    return JSONResponse({"ok": False, "msg": msg}, status_code=status, headers=headers)


def add_error_handlers(app: FastAPI) -> None:
    """Answer ApiError, CommandError, validation errors and Starlette's HTTP errors as Problems."""

    async def api_error(_request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, ApiError)
        return problem(exc.status, exc.msg, exc.headers)

    async def command_error(_request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, CommandError)
        return problem(exc.status, exc.msg)

    async def validation_error(_request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, RequestValidationError)
        return problem(400, _describe_validation(exc))

    async def http_error(request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, StarletteHTTPException)
        msg = str(exc.detail)
        headers = dict(getattr(exc, "headers", None) or {})
        if exc.status_code in (404, 405):
            msg = f"{msg}: {request.method} {request.url.path}; the API is described at /docs"
        if exc.status_code == 405:
            headers["Allow"] = ", ".join(allowed_methods(app, request.scope))
        if exc.status_code == 413:
            msg = _too_large(request.scope.get(MAX_BODY_SIZE_SCOPE_KEY))
        return problem(exc.status_code, msg, headers or None)

    app.add_exception_handler(ApiError, api_error)
    app.add_exception_handler(CommandError, command_error)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(StarletteHTTPException, http_error)


def allowed_methods(app: FastAPI, scope: Scope) -> list[str]:
    """Every method some route takes at this request's path (Starlette names only the first route's)."""
    methods: set[str] = set()
    for route in app.router.routes:
        match, _ = route.matches({**scope, "method": ""})
        if match is not Match.NONE:
            methods |= getattr(route, "methods", None) or set()
    return sorted(methods)


def document_errors_as_sent(app: FastAPI) -> None:
    """The OpenAPI schema lists a bad request as what the API sends (400, a `Problem`), not FastAPI's 422."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = generate()
            for operations in schema.get("paths", {}).values():
                for operation in operations.values():
                    responses = operation.get("responses", {})
                    if responses.pop("422", None) is not None and "400" not in responses:
                        responses["400"] = {"description": "Bad Request", "content": {
                            "application/json": {"schema": {"$ref": "#/components/schemas/Problem"}}}}
            for unused in ("HTTPValidationError", "ValidationError"):
                schema.get("components", {}).get("schemas", {}).pop(unused, None)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


def _describe_validation(exc: RequestValidationError) -> str:
    parts = []
    for error in exc.errors()[:5]:
        where = [str(p) for p in error.get("loc", ()) if p not in ("body",)]
        place = where[0] if where and where[0] in ("query", "path", "header", "cookie") else "body"
        name = ".".join(p for p in where if p != place) or "the body"
        parts.append(f"{name} ({place}): {error.get('msg', 'invalid')}")
    return "; ".join(parts) or "invalid request"


class TooLargeAsProblem:
    """Starlette answers a body declared over its limit with a plain-text 413: say it as a Problem."""

    def __init__(self, app: ASGIApp):
        self._app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self._app(scope, receive, send)
            return
        replaced = False

        async def send_problem(message: Message) -> None:
            nonlocal replaced
            if message["type"] == "http.response.start" and message["status"] == 413:
                kind = dict(message.get("headers", [])).get(b"content-type", b"")
                replaced = kind.startswith(b"text/plain")
                if replaced:
                    await problem(413, _too_large(scope.get(MAX_BODY_SIZE_SCOPE_KEY)))(scope, receive, send)
                    return
            if not (replaced and message["type"] == "http.response.body"):
                await send(message)

        await self._app(scope, receive, send_problem)


def _too_large(limit: object) -> str:
    if not isinstance(limit, int) or not limit:
        return "request body too large"
    size = (f"{limit // 2**20} MB" if limit % 2**20 == 0 else f"{limit // 1024} KB" if limit % 1024 == 0
            else f"{limit} bytes")
    return f"request body too large: at most {size} here"
