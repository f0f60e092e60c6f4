"""The WebSocket /ws: authentication, the greeting, each frame in and its one answer, the status ticker."""

import asyncio
import contextlib
import json

from fastapi import FastAPI, WebSocket
from starlette.websockets import WebSocketDisconnect

from rdbot.web.auth import COOKIE, same_origin
from rdbot.web.commands import CommandError, parse_command
from rdbot.web.context import WebContext
from rdbot.web.hub import Client, encode
from rdbot.web.mapimage import map_scale
from rdbot.web.views import is_staff, map_info, status_for

MAX_WS_FRAME = 16_384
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


async def _read_socket(ctx: WebContext, websocket: WebSocket, client: Client) -> None:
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


async def _handle_frame(ctx: WebContext, client: Client, text: str) -> None:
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
