"""The ASGI app: SPEC §5's API, the WebSocket /ws and the dashboard, over a RobotService.

    app = create_app(service, open_accounts(data_dir, service.site_map.room_names()))
    uvicorn.run(app, host="127.0.0.1", port=8080)

Every error is a JSON body {"ok": false, "msg": "..."} with a 4xx status; OpenAPI lives at /docs.
"""

import asyncio
import contextlib
import json
import logging
import math
import time
from collections.abc import AsyncIterator, Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import urlsplit

from fastapi import Depends, FastAPI, Query, WebSocket
from fastapi import Request as HttpRequest
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.security import APIKeyCookie, HTTPAuthorizationCredentials, HTTPBearer
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send
from starlette.websockets import WebSocketDisconnect

from rdbot.brain.api import Actor, Role
from rdbot.geometry import Detection
from rdbot.sites.spelling import room_spelling
from rdbot.vision import CameraModel
from rdbot.web.accounts import Accounts
from rdbot.web.camera import camera_routes
from rdbot.web.commands import CommandError, parse_command
from rdbot.web.hub import Client, Hub, encode
from rdbot.web.mapimage import map_scale, render_map_png
from rdbot.web.service import RobotService, SubmitResult
from rdbot.web.sessions import LoginLimiter, Session, Sessions
from rdbot.web.views import is_staff, map_info, orders_for, status_for

COOKIE = "rd_session"
MAX_WS_FRAME = 16_384
MAX_MARKER_ID = 249  # DICT_4X4_250
WS_UNAUTHORIZED = 4401
WS_FORBIDDEN = 4403
_STATIC = Path(__file__).parent / "static"
_SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
_SECURITY_HEADERS = [
    (b"content-security-policy", b"default-src 'self'; img-src 'self' data:; object-src 'none'; "
     b"frame-ancestors 'none'; base-uri 'none'; form-action 'self'"),
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"no-referrer"),
]
# /docs and /redoc run an inline start-up script; their assets are served here (fastapi-offline), no CDN
_DOCS_CSP = b"default-src 'self' 'unsafe-inline'; img-src 'self' data:; worker-src 'self' blob:"

log = logging.getLogger("rdbot.web")


class Problem(BaseModel):
    """Every error body."""

    ok: bool = False
    msg: str


class OrderIn(BaseModel):
    """A new delivery: the room, and optionally the order's id (one is drawn when absent)."""

    room: str = Field(examples=["F-024"])
    id: str | None = Field(default=None, examples=["o-1"])


class _ApiError(Exception):
    def __init__(self, status: int, msg: str, headers: dict[str, str] | None = None):
        super().__init__(msg)
        self.status, self.msg, self.headers = status, msg, headers


@dataclass(slots=True)
class _Context:
    service: RobotService
    accounts: Accounts
    sessions: Sessions
    limiter: LoginLimiter
    clock: Callable[[], float]
    trusted_origins: frozenset[str]
    status_period_s: float
    hub: Hub = field(default_factory=Hub)
    map_png: bytes | None = None

    def session(self, token: str | None) -> Session | None:
        return self.sessions.get(token, self.clock()) if token else None


_bearer = HTTPBearer(auto_error=False, description="the token returned by POST /auth")
_cookie = APIKeyCookie(name=COOKIE, auto_error=False, description="set by POST /auth")
_PROBLEMS: dict[int | str, dict[str, Any]] = {
    code: {"model": Problem} for code in (400, 401, 403, 404, 409, 429)
}


def create_app(
    service: RobotService,
    accounts: Accounts,
    *,
    sessions: Sessions | None = None,
    limiter: LoginLimiter | None = None,
    clock: Callable[[], float] = time.monotonic,
    trusted_origins: Sequence[str] = (),
    status_period_s: float = 1.0,
    camera: CameraModel | None = None,
) -> FastAPI:
    """The web app serving `service` to staff and patients authenticated by `accounts`.

    `clock` (monotonic seconds) times sessions and the log-in limiter; `trusted_origins` lists
    extra origins (e.g. "https://robot.ward-3.example") allowed to send state-changing requests
    besides the page's own; `status_period_s` is how often each dashboard gets a `snapshot`
    (the whole /status body for its actor; also sent on connecting and on `hello`); `camera` is
    the phone's calibration for POST /camera/frame (None: the default 60° pinhole).
    """
    ctx = _Context(
        service, accounts, sessions or Sessions(), limiter or LoginLimiter(), clock,
        frozenset(o.rstrip("/") for o in trusted_origins), status_period_s,
    )

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        ctx.hub.bind(asyncio.get_running_loop())
        unsubscribe = service.subscribe(ctx.hub.publish)
        defaults = accounts.defaults_in_force()
        if defaults:
            log.warning("demonstration defaults in force (%s): change them with `rdbot users`",
                        ", ".join(defaults))
        ticker = asyncio.create_task(_status_loop(ctx))
        try:
            yield
        finally:
            ticker.cancel()
            unsubscribe()

    app = FastAPIOffline(
        title="R.D robot",
        version="1",
        description="Hospital delivery robot: status, orders, log-in, camera detections, floor plan. "
        "Authenticate with POST /auth, then the cookie or `Authorization: Bearer <token>`.",
        lifespan=lifespan,
        swagger_ui_parameters={"validatorUrl": None},  # the public validator is not reachable offline
    )
    _add_error_handlers(app)
    _document_errors_as_sent(app)
    _add_auth_routes(app, ctx)
    _add_robot_routes(app, ctx)
    app.include_router(camera_routes(lambda req, token: _camera_or_staff(ctx, req, token), service, camera))
    _add_socket_route(app, ctx)
    _add_page_routes(app)
    app.add_middleware(_SecurityHeaders)
    return app


# ---- errors -------------------------------------------------------------------------------------


def _problem(status: int, msg: str, headers: dict[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"ok": False, "msg": msg}, status_code=status, headers=headers)


def _add_error_handlers(app: FastAPI) -> None:
    async def api_error(_request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, _ApiError)
        return _problem(exc.status, exc.msg, exc.headers)

    async def command_error(_request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, CommandError)
        return _problem(exc.status, exc.msg)

    async def validation_error(_request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, RequestValidationError)
        return _problem(400, _describe_validation(exc))

    async def http_error(request: HttpRequest, exc: Exception) -> JSONResponse:
        assert isinstance(exc, StarletteHTTPException)
        msg = str(exc.detail)
        if exc.status_code in (404, 405):
            msg = f"{msg}: {request.method} {request.url.path}; the API is described at /docs"
        return _problem(exc.status_code, msg, getattr(exc, "headers", None))

    app.add_exception_handler(_ApiError, api_error)
    app.add_exception_handler(CommandError, command_error)
    app.add_exception_handler(RequestValidationError, validation_error)
    app.add_exception_handler(StarletteHTTPException, http_error)


def _document_errors_as_sent(app: FastAPI) -> None:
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


class _SecurityHeaders:
    """Adds the security headers to every HTTP response (a lighter Docs policy for /docs)."""

    def __init__(self, app: ASGIApp):
        self._app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self._app(scope, receive, send)
            return
        docs = scope["path"] in ("/docs", "/docs/oauth2-redirect", "/redoc")

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                for name, value in _SECURITY_HEADERS:
                    if docs and name == b"content-security-policy":
                        value = _DOCS_CSP
                    headers.append((name, value))
                message = {**message, "headers": headers}
            await send(message)

        await self._app(scope, receive, send_with_headers)


# ---- authentication -----------------------------------------------------------------------------


def _token(request: HttpRequest | WebSocket, bearer: HTTPAuthorizationCredentials | None) -> str | None:
    if bearer is not None and bearer.credentials:
        return bearer.credentials
    return request.cookies.get(COOKIE) or None


def _same_origin(headers: Any, trusted: frozenset[str]) -> bool:
    """Whether the request's Origin (if any) is the page's own host or a trusted origin."""
    origin = headers.get("origin")
    if origin is None:
        return True
    if origin.rstrip("/") in trusted:
        return True
    parts = urlsplit(origin)
    return bool(parts.scheme in ("http", "https") and parts.netloc) and parts.netloc == headers.get("host")


def _auth_dependencies(ctx: _Context) -> tuple[Callable[..., Any], Callable[..., Any]]:
    async def current_actor(
        request: HttpRequest,
        bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
        _cookie_value: Annotated[str | None, Depends(_cookie)],
    ) -> Actor:
        token = _token(request, bearer)
        session = ctx.session(token)
        if session is None:
            raise _ApiError(401, "log in first: POST /auth, then send the cookie or a Bearer token")
        by_cookie = bearer is None
        if by_cookie and request.method not in _SAFE_METHODS and not _same_origin(
            request.headers, ctx.trusted_origins
        ):
            raise _ApiError(403, "cross-site request refused: send it from the dashboard's own page")
        return session.actor

    async def staff_actor(actor: Annotated[Actor, Depends(current_actor)]) -> Actor:
        if not is_staff(actor):
            raise _ApiError(403, "staff only: log in as staff")
        return actor

    return current_actor, staff_actor


def _add_auth_routes(app: FastAPI, ctx: _Context) -> None:
    current_actor, _staff = _auth_dependencies(ctx)
    form_schema = {
        "requestBody": {
            "required": False,
            "content": {
                "application/x-www-form-urlencoded": {
                    "schema": {
                        "type": "object",
                        "properties": {k: {"type": "string"} for k in ("user", "pass", "room", "pin")},
                    }
                }
            },
        }
    }

    @app.post("/auth", tags=["log-in"], responses=_PROBLEMS, openapi_extra=form_schema)
    async def auth(
        request: HttpRequest,
        role: Annotated[str, Query(description="staff or patient")],
        user: Annotated[str | None, Query(description="staff user name")] = None,
        password: Annotated[str | None, Query(alias="pass", description="staff password")] = None,
        room: Annotated[str | None, Query(description="patient's room, e.g. F-024")] = None,
        pin: Annotated[str | None, Query(description="patient's PIN")] = None,
    ) -> JSONResponse:
        """Log in: staff send `user` and `pass`, patients `room` and `pin` (form fields or query)."""
        if not _same_origin(request.headers, ctx.trusted_origins):
            raise _ApiError(403, "cross-site log-in refused: log in from the dashboard's own page")
        fields = {"user": user, "pass": password, "room": room, "pin": pin}
        fields.update(await _form_fields(request))
        if role == Role.STAFF:
            actor, secret_ok = await _check_staff(ctx, request, fields)
        elif role == Role.PATIENT:
            actor, secret_ok = await _check_patient(ctx, request, fields)
        else:
            raise _ApiError(400, f"role must be staff or patient, got {role!r}")
        if not secret_ok:
            raise _ApiError(401, "wrong user name or password" if role == Role.STAFF else "wrong room or PIN")
        session = ctx.sessions.open(actor, ctx.clock())
        body = {"ok": True, "token": session.token, "role": actor.role.value, "name": actor.name}
        if actor.room is not None:
            body["room"] = actor.room
        response = JSONResponse(body)
        response.set_cookie(
            COOKIE, session.token, max_age=int(session.expires_at - ctx.clock()), httponly=True,
            samesite="strict", secure=request.url.scheme == "https", path="/",
        )
        return response

    @app.post("/logout", tags=["log-in"], responses=_PROBLEMS)
    async def logout(
        request: HttpRequest,
        bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
        _actor: Annotated[Actor, Depends(current_actor)],
    ) -> JSONResponse:
        """End the session: its token stops working and its sockets close."""
        token = _token(request, bearer)
        if token:
            ctx.sessions.close(token)
        response = JSONResponse({"ok": True})
        response.delete_cookie(COOKIE, path="/", httponly=True, samesite="strict")
        return response

    @app.get("/me", tags=["log-in"], responses=_PROBLEMS)
    async def me(actor: Annotated[Actor, Depends(current_actor)]) -> dict[str, Any]:
        """Who is logged in, whether this is a simulation; staff: the demonstration defaults in force.

        `warnings` says it in a sentence, `defaults` lists it for the page to say in its language:
        `{"staff": [user names], "pin_rooms": number of rooms}`.
        """
        body: dict[str, Any] = {"ok": True, "role": actor.role.value, "name": actor.name,
                                "room": actor.room, "simulation": ctx.service.simulation}
        defaults = ctx.accounts.defaults_in_force()
        if is_staff(actor):
            body["warnings"] = [f"demonstration defaults in force ({', '.join(defaults)}):"
                                " change them with `rdbot users`"] if defaults else []
            body["defaults"] = {"staff": ctx.accounts.default_staff(),
                                "pin_rooms": len(ctx.accounts.default_pin_rooms())}
        return body


async def _form_fields(request: HttpRequest) -> dict[str, str]:
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind not in ("application/x-www-form-urlencoded", "multipart/form-data"):
        return {}
    try:
        form = await request.form()
    except Exception as exc:  # python-multipart raises several types for a malformed body
        raise _ApiError(400, f"unreadable form body ({exc}); send user/pass or room/pin fields") from exc
    found = {}
    for key in ("user", "pass", "room", "pin"):
        value = form.get(key)
        if value is not None and not isinstance(value, str):
            raise _ApiError(400, f"form field {key}: expected text, got a file")
        if value is not None:
            found[key] = value
    return found


def _client_key(request: HttpRequest) -> str:
    return "client:" + (request.client.host if request.client else "unknown")


def _rate_check(ctx: _Context, keys: list[str]) -> None:
    wait = ctx.limiter.retry_after(keys, ctx.clock())
    if wait is not None:
        seconds = max(1, math.ceil(wait))
        raise _ApiError(429, f"too many failed log-ins: try again in {seconds} s",
                        headers={"Retry-After": str(seconds)})


async def _check_staff(
    ctx: _Context, request: HttpRequest, fields: dict[str, str | None]
) -> tuple[Actor, bool]:
    user, password = fields["user"], fields["pass"]
    if not user or password is None:
        raise _ApiError(400, "staff log-in needs the fields `user` and `pass`")
    account_key = "staff:" + user
    keys = [_client_key(request), account_key]
    _rate_check(ctx, keys)
    # scrypt takes 0.1-0.3 s: off the event loop, which also carries the robot's serial line
    ok = await run_in_threadpool(ctx.accounts.verify_staff, user, password)
    _record_attempt(ctx, keys, account_key, ok)
    return Actor(Role.STAFF, user), ok


async def _check_patient(
    ctx: _Context, request: HttpRequest, fields: dict[str, str | None]
) -> tuple[Actor, bool]:
    room, pin = fields["room"], fields["pin"]
    if not room or pin is None:
        raise _ApiError(400, "patient log-in needs the fields `room` and `pin`")
    room = room_spelling(ctx.accounts.rooms, room)
    account_key = "room:" + room
    keys = [_client_key(request), account_key]
    _rate_check(ctx, keys)
    ok = await run_in_threadpool(ctx.accounts.verify_patient, room, pin)
    _record_attempt(ctx, keys, account_key, ok)
    return Actor(Role.PATIENT, f"patient {room}", room), ok


def _record_attempt(ctx: _Context, keys: list[str], account_key: str, ok: bool) -> None:
    if ok:
        ctx.limiter.succeeded(account_key)
    else:
        ctx.limiter.failed(keys, ctx.clock())


# ---- the robot ----------------------------------------------------------------------------------


def _add_robot_routes(app: FastAPI, ctx: _Context) -> None:
    current_actor, staff_actor = _auth_dependencies(ctx)
    service = ctx.service
    rooms = service.site_map.room_names()

    @app.get("/health", tags=["robot"])
    async def health() -> dict[str, Any]:
        """Liveness for supervisors and load balancers; no log-in needed."""
        return {"ok": True, "simulation": service.simulation}

    @app.get("/status", tags=["robot"], responses=_PROBLEMS)
    async def status(actor: Annotated[Actor, Depends(current_actor)]) -> dict[str, Any]:
        """Position (x, y in metres, angle in degrees), state, sensors, tray button, battery, order."""
        return {"ok": True, **_status(ctx, actor)}

    @app.get("/orders", tags=["orders"], responses=_PROBLEMS)
    async def list_orders(
        actor: Annotated[Actor, Depends(current_actor)],
        limit: Annotated[int, Query(ge=1, le=1000, description="newest first")] = 200,
    ) -> dict[str, Any]:
        """Staff: every order with id, room, state and times; a patient: their own room's."""
        found = service.orders() if is_staff(actor) else service.orders(room=actor.room)
        return {"ok": True, "orders": orders_for(actor, found)[:limit]}

    @app.post("/orders", tags=["orders"], status_code=201, responses=_PROBLEMS)
    async def create_order(order: OrderIn, actor: Annotated[Actor, Depends(staff_actor)]) -> dict[str, Any]:
        """Order a delivery to a room (staff); 409 when the robot refuses (queue full, duplicate id...)."""
        payload = {"action": "new_order", "order": order.model_dump()}
        request = parse_command(actor, payload, rooms, service.simulation)
        result = _accepted(await service.submit(request))
        return {"ok": True, "order": dict(result.data.get("order", request.fields["order"]))}

    @app.delete("/orders/{order_id}", tags=["orders"], responses=_PROBLEMS)
    async def cancel_order(
        order_id: str, actor: Annotated[Actor, Depends(staff_actor)]
    ) -> dict[str, Any]:
        """Cancel an order (staff): a queued one leaves the queue, the current one returns home."""
        request = parse_command(actor, {"action": "order_cancelled", "id": order_id}, rooms,
                                service.simulation)
        if not any(str(o.get("id")) == request.fields["id"] for o in service.orders()):
            raise _ApiError(404, f"no order {order_id!r}; GET /orders lists them")
        result = _accepted(await service.submit(request))
        return {"ok": True, **result.data}

    @app.get("/audit", tags=["orders"], responses=_PROBLEMS)
    async def audit(
        _actor: Annotated[Actor, Depends(staff_actor)],
        limit: Annotated[int, Query(ge=1, le=1000, description="newest first")] = 200,
    ) -> dict[str, Any]:
        """The chain-of-custody record (staff): who ordered, loaded, opened, cancelled, and when."""
        return {"ok": True, "audit": [dict(row) for row in service.audit(limit)]}

    @app.get("/map", tags=["floor plan"], responses=_PROBLEMS)
    async def map_metadata(_actor: Annotated[Actor, Depends(current_actor)]) -> dict[str, Any]:
        """The floor plan's size, scales, markers and rooms; the image is at /map.png."""
        return {"ok": True, **map_info(service.site_map, map_scale(service.site_map.walls))}

    @app.get("/map.png", tags=["floor plan"], responses={200: {"content": {"image/png": {}}}, **_PROBLEMS},
             response_class=Response)
    async def map_image(_actor: Annotated[Actor, Depends(current_actor)]) -> Response:
        """The floor plan's walls as a PNG (rendered once, then cached)."""
        if ctx.map_png is None:
            ctx.map_png = await run_in_threadpool(render_map_png, service.site_map.walls)
        headers = {"Cache-Control": "private, max-age=3600"}
        return Response(ctx.map_png, media_type="image/png", headers=headers)

    @app.get("/aruco", tags=["robot"], responses=_PROBLEMS)
    async def aruco(
        request: HttpRequest,
        bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
        marker_id: Annotated[int, Query(alias="id", description="marker id, 0-249 (DICT_4X4_250)")],
        range_m: Annotated[float | None, Query(alias="range", gt=0, allow_inf_nan=False,
                                               description="camera-to-marker distance, metres")] = None,
        bearing: Annotated[float | None, Query(ge=-180, le=180, allow_inf_nan=False,
                                               description="marker direction from the heading, "
                                               "degrees, clockwise")] = None,
        yaw: Annotated[float | None, Query(ge=-180, le=180, allow_inf_nan=False,
                                           description="marker's turn seen by the camera, degrees")] = None,
        token: Annotated[str | None, Query(description="the camera token (or send it as Bearer)")] = None,
    ) -> dict[str, Any]:
        """A marker seen by the phone camera. Callers: staff, or the camera with its token."""
        _camera_or_staff(ctx, request, token or _token(request, bearer))
        if not 0 <= marker_id <= MAX_MARKER_ID:
            raise _ApiError(400, f"id must be a marker id 0-{MAX_MARKER_ID} (DICT_4X4_250), got {marker_id}")
        if bearing is not None and range_m is None:
            raise _ApiError(400, "bearing needs range: send both, or the id alone")
        result = _accepted(await service.detection(Detection.from_degrees(marker_id, range_m, bearing, yaw)))
        return {"ok": True, **result.data}


def _status(ctx: _Context, actor: Actor, snapshot: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What `actor` may see of the robot now (a patient's code comes from their room's order rows)."""
    snapshot = ctx.service.snapshot() if snapshot is None else snapshot
    own = () if is_staff(actor) else ctx.service.orders(room=actor.room)
    return status_for(actor, snapshot, own)


def _camera_or_staff(ctx: _Context, request: HttpRequest, token: str | None) -> Actor:
    """The caller of /aruco and /camera: `token` from ?token= or Bearer, else the cookie's (same origin)."""
    if token is None:
        token = request.cookies.get(COOKIE)
        cross = request.method not in _SAFE_METHODS and not _same_origin(request.headers, ctx.trusted_origins)
        if token and cross:
            raise _ApiError(403, "cross-site request refused: send it from the robot's own page")
    session = ctx.session(token)
    if session is not None and is_staff(session.actor):
        return session.actor
    keys = [_client_key(request), "camera"]
    _rate_check(ctx, keys)
    if token and ctx.accounts.verify_camera(token):
        return Actor(Role.SYSTEM, "camera")
    if token:
        ctx.limiter.failed(keys, ctx.clock())
    raise _ApiError(401, f"{request.method} {request.url.path}: log in as staff, or send the camera token "
                    "(`rdbot users camera-token`)")


def _accepted(result: SubmitResult) -> SubmitResult:
    if not result.ok:
        raise _ApiError(409, result.error or "the robot refused the request")
    return result


# ---- the WebSocket ------------------------------------------------------------------------------


def _add_socket_route(app: FastAPI, ctx: _Context) -> None:
    @app.websocket("/ws")
    async def socket(websocket: WebSocket, token: str | None = None) -> None:
        if not _same_origin(websocket.headers, ctx.trusted_origins):
            await websocket.close(code=WS_FORBIDDEN, reason="cross-site socket refused")
            return
        bearer = websocket.headers.get("authorization", "")
        token = token or (bearer[7:] if bearer.lower().startswith("bearer ") else None)
        token = token or websocket.cookies.get(COOKIE)
        session = ctx.session(token)
        await websocket.accept()
        if session is None:
            await websocket.send_text(encode("error", {"msg": "log in first: POST /auth"}))
            await websocket.close(code=WS_UNAUTHORIZED, reason="log in first")
            return
        client = ctx.hub.join(session.actor, token)
        try:
            _greet(ctx, client)
            await _run_socket(ctx, websocket, client)
        finally:
            ctx.hub.leave(client)


def _greet(ctx: _Context, client: Client) -> None:
    service = ctx.service
    actor = client.actor
    client.push(encode("hello", {"role": actor.role.value, "name": actor.name, "room": actor.room,
                                 "simulation": service.simulation}))
    client.push(encode("map_info", map_info(service.site_map, map_scale(service.site_map.walls))))
    client.push(encode("snapshot", _status(ctx, actor)))


async def _run_socket(ctx: _Context, websocket: WebSocket, client: Client) -> None:
    reader = asyncio.create_task(_read_socket(ctx, websocket, client))
    writer = asyncio.create_task(_write_socket(websocket, client))
    done, pending = await asyncio.wait({reader, writer}, return_when=asyncio.FIRST_COMPLETED)
    for task in pending:
        task.cancel()
    for task in pending:
        with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError):
            await task
    for task in done:
        with contextlib.suppress(WebSocketDisconnect, RuntimeError):
            task.result()


async def _write_socket(websocket: WebSocket, client: Client) -> None:
    while True:
        frame = await client.outbox.get()
        if frame is None:
            await websocket.close(code=client.close_code, reason=client.close_reason)
            return
        await websocket.send_text(frame)


async def _read_socket(ctx: _Context, websocket: WebSocket, client: Client) -> None:
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return
        text = message.get("text")
        if text is None:
            client.push(encode("error", {"msg": "send JSON text frames, not binary"}))
            continue
        if ctx.session(client.token) is None:
            client.end(WS_UNAUTHORIZED, "session expired: log in again")
            return
        await _handle_frame(ctx, client, text)


async def _handle_frame(ctx: _Context, client: Client, text: str) -> None:
    if len(text) > MAX_WS_FRAME:
        client.push(encode("error", {"msg": f"message too long: at most {MAX_WS_FRAME} characters"}))
        return
    try:
        payload = json.loads(text)
    except json.JSONDecodeError as exc:
        client.push(encode("error", {"msg": f"not JSON ({exc.msg} at character {exc.pos})"}))
        return
    if not isinstance(payload, dict) or not isinstance(payload.get("action"), str):
        client.push(encode("error", {"msg": 'send a JSON object with an "action", e.g. {"action": "hello"}'}))
        return
    name = payload["action"]
    if name == "hello":
        _greet(ctx, client)
        return
    if name == "ping":
        client.push(encode("pong", {}))
        return
    service = ctx.service
    try:
        request = parse_command(client.actor, payload, service.site_map.room_names(), service.simulation)
        result = await service.submit(request)
    except CommandError as exc:
        client.push(encode("error", {"request": name, "msg": exc.msg}))
        return
    if result.ok:
        client.push(encode("ack", {"request": name, **result.data}))
    else:
        client.push(encode("error", {"request": name, "msg": result.error or "refused"}))


async def _status_loop(ctx: _Context) -> None:
    """Every `status_period_s`: each dashboard gets a `snapshot`; sockets of ended sessions close."""
    while True:
        await asyncio.sleep(ctx.status_period_s)
        snapshot = ctx.service.snapshot()
        staff_frame = None
        for client in ctx.hub.clients:
            if client.token is not None and ctx.session(client.token) is None:
                client.end(WS_UNAUTHORIZED, "session ended: log in again")
            elif is_staff(client.actor):
                staff_frame = staff_frame or encode("snapshot", status_for(client.actor, snapshot))
                client.push(staff_frame)
            else:
                client.push(encode("snapshot", _status(ctx, client.actor, snapshot)))


# ---- the dashboard page -------------------------------------------------------------------------


def _add_page_routes(app: FastAPI) -> None:
    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(_STATIC / "index.html", headers={"Cache-Control": "no-cache"})

    app.mount("/static", StaticFiles(directory=_STATIC), name="static")
