"""The WebSocket /ws: authentication, the greeting, each frame in and its one answer, the status ticker.

Every frame a dashboard sends gets exactly one answer, to it alone: `ack`, `pong`, the greeting,
or one `error` — whatever the frame holds (binary, not JSON, nested 16,000 deep, a 5,000-digit
number, over `MAX_WS_FRAME` characters) — and the socket stays open. A socket that has sent
`MAX_BAD_FRAMES` frames the server could not act on is closed with 1008. A message over
`MAX_WS_MESSAGE_BYTES` is not read at all: the server (uvicorn's `ws_max_size`) closes with 1009.
"""

import asyncio
import contextlib
import json

from fastapi import FastAPI, WebSocket
from starlette.websockets import WebSocketDisconnect

from rdbot.vocab import quoted
from rdbot.web.auth import COOKIE, same_origin
from rdbot.web.commands import CommandError, parse_command
from rdbot.web.context import WebContext
from rdbot.web.hub import Client, encode
from rdbot.web.mapimage import map_scale
from rdbot.web.views import is_staff, map_info, status_for

MAX_WS_FRAME = 16_384
"""Characters of a text frame the dashboard's socket acts on; a longer one gets an `error`."""
MAX_WS_MESSAGE_BYTES = 1 << 20
"""Bytes of one WebSocket message the server reads at all (uvicorn's ws_max_size): beyond, it closes 1009."""
MAX_BAD_FRAMES = 32
"""Frames the server could not act on (garbage, refused fields) before the socket is closed 1008."""
WS_POLICY = 1008
_CLOSE_GRACE_S = 5.0  # how long a socket being closed may take to send what it still has
WS_UNAUTHORIZED = 4401
WS_FORBIDDEN = 4403


def add_socket_route(app: FastAPI, ctx: WebContext) -> None:
    """Add /ws."""

    @app.websocket("/ws")
    async def socket(websocket: WebSocket, token: str | None = None) -> None:
        if not same_origin(websocket.headers, ctx.trusted_origins):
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


def _greet(ctx: WebContext, client: Client) -> None:
    service = ctx.service
    actor = client.actor
    client.push(encode("hello", {"role": actor.role.value, "name": actor.name, "room": actor.room,
                                 "simulation": service.simulation}))
    client.push(encode("map_info", map_info(service.site_map, map_scale(service.site_map.walls))))
    client.push(encode("snapshot", ctx.status(actor)))


async def _run_socket(ctx: WebContext, websocket: WebSocket, client: Client) -> None:
    reader = asyncio.create_task(_read_socket(ctx, websocket, client))
    writer = asyncio.create_task(_write_socket(websocket, client))
    done, pending = await asyncio.wait({reader, writer}, return_when=asyncio.FIRST_COMPLETED)
    if reader in done and not reader.cancelled() and reader.exception() is None and reader.result():
        # the reader asked for the close: the writer sends what is pending, then the close frame
        done, pending = await asyncio.wait({writer}, timeout=_CLOSE_GRACE_S)
        done.add(reader)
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


async def _read_socket(ctx: WebContext, websocket: WebSocket, client: Client) -> bool:
    """Answer frames until the client leaves (False) or must be closed (True: `client.end` said how)."""
    bad = 0
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return False
        if ctx.session(client.token) is None:
            client.end(WS_UNAUTHORIZED, "session expired: log in again")
            return True
        text = message.get("text")
        if text is None:
            refusal: str | dict[str, str] | None = "send JSON text frames, not binary"
        else:
            refusal = await _handle_frame(ctx, client, text)
        if refusal is not None:
            client.push(encode("error", refusal if isinstance(refusal, dict) else {"msg": refusal}))
            bad += 1
            if bad >= MAX_BAD_FRAMES:
                client.end(WS_POLICY, f"{bad} messages the robot could not use: fix the client",
                           after_pending=True)
                return True


async def _handle_frame(ctx: WebContext, client: Client, text: str) -> str | dict[str, str] | None:
    """Act on one text frame; what to tell the sender when it was unusable (None: it was answered)."""
    if len(text) > MAX_WS_FRAME:
        return f"message too long ({len(text)} characters): at most {MAX_WS_FRAME}"
    try:
        payload = json.loads(text)
    except json.JSONDecodeError as exc:
        return f"not JSON ({exc.msg} at character {exc.pos})"
    except RecursionError:
        return "not usable JSON: nested too deeply"
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        return f"not usable JSON: {quoted(str(exc), bare=True)}"
    if not isinstance(payload, dict) or not isinstance(payload.get("action"), str):
        return 'send a JSON object with an "action", e.g. {"action": "hello"}'
    name = payload["action"]
    if name == "hello":
        _greet(ctx, client)
        return None
    if name == "ping":
        client.push(encode("pong", {}))
        return None
    service = ctx.service
    try:
        request = parse_command(client.actor, payload, service.site_map.room_names(), service.simulation)
    except CommandError as exc:
        return {"request": quoted(name, bare=True), "msg": exc.msg}
    with ctx.hub.refusals() as refused:  # the robot's refusal goes to this client alone
        result = await service.submit(request)
    if result.ok:
        client.push(encode("ack", {"request": name, **result.data}))
    else:  # under the name the robot gave it (robot_busy: its queue is full), else `error`
        action = refused[-1].action if refused else "error"
        client.push(encode(action, {"request": name, "msg": result.error or "refused"}))
    return None


async def status_loop(ctx: WebContext) -> None:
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
                client.push(encode("snapshot", ctx.status(client.actor, snapshot)))
