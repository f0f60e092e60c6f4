"""The robot's routes: /health, /status, /orders, /audit, and /aruco (a marker seen by the phone camera)."""

import math
from typing import Annotated, Any

from fastapi import Depends, FastAPI, Query
from fastapi import Request as HttpRequest
from fastapi.security import HTTPAuthorizationCredentials
from pydantic import BaseModel, Field

from rdbot.brain.api import Actor, Role
from rdbot.geometry import Detection
from rdbot.web.auth import auth_dependencies, bearer_scheme, token_of
from rdbot.web.commands import parse_command
from rdbot.web.context import WebContext
from rdbot.web.echo import quoted
from rdbot.web.limits import camera_key, rate_check
from rdbot.web.problems import PROBLEMS, ApiError
from rdbot.web.service import SubmitResult
from rdbot.web.views import is_staff, orders_for

MAX_MARKER_ID = 249  # DICT_4X4_250


class OrderIn(BaseModel):
    """A new delivery: the room, and optionally the order's id (one is drawn when absent)."""

    room: str = Field(examples=["F-024"])
    id: str | None = Field(default=None, examples=["o-1"])


def add_robot_routes(app: FastAPI, ctx: WebContext) -> None:
    """Add /health, /status, /orders, /orders/{id}, /audit and /aruco."""
    current_actor, staff_actor = auth_dependencies(ctx)
    service = ctx.service
    rooms = service.site_map.room_names()

    @app.get("/health", tags=["robot"])
    async def health() -> dict[str, Any]:
        """Liveness for supervisors and load balancers; no log-in needed."""
        return {"ok": True, "simulation": service.simulation}

    @app.get("/status", tags=["robot"], responses=PROBLEMS)
    async def status(actor: Annotated[Actor, Depends(current_actor)]) -> dict[str, Any]:
        """Position (x, y in metres, angle in degrees), state, sensors, tray button, battery, order."""
        return {"ok": True, **ctx.status(actor)}

    @app.get("/orders", tags=["orders"], responses=PROBLEMS)
    async def list_orders(
        actor: Annotated[Actor, Depends(current_actor)],
        limit: Annotated[int, Query(ge=1, le=1000, description="newest first")] = 200,
    ) -> dict[str, Any]:
        """Staff: every order with id, room, state and times; a patient: their own room's."""
        found = service.orders() if is_staff(actor) else service.orders(room=actor.room)
        return {"ok": True, "orders": orders_for(actor, found)[:limit]}

    @app.post("/orders", tags=["orders"], status_code=201, responses=PROBLEMS)
    async def create_order(order: OrderIn, actor: Annotated[Actor, Depends(staff_actor)]) -> dict[str, Any]:
        """Order a delivery to a room (staff); 409 when the robot refuses (queue full, duplicate id...)."""
        payload = {"action": "new_order", "order": order.model_dump()}
        request = parse_command(actor, payload, rooms, service.simulation)
        result = _accepted(await service.submit(request))
        return {"ok": True, "order": dict(result.data.get("order", request.fields["order"]))}

    @app.delete("/orders/{order_id}", tags=["orders"], responses=PROBLEMS)
    async def cancel_order(
        order_id: str, actor: Annotated[Actor, Depends(staff_actor)]
    ) -> dict[str, Any]:
        """Cancel an order (staff): a queued one leaves the queue, the current one returns home."""
        request = parse_command(actor, {"action": "order_cancelled", "id": order_id}, rooms,
                                service.simulation)
        if not any(str(o.get("id")) == request.fields["id"] for o in service.orders()):
            raise ApiError(404, f"no order {quoted(order_id)}; GET /orders lists them")
        result = _accepted(await service.submit(request))
        return {"ok": True, **result.data}

    @app.get("/audit", tags=["orders"], responses=PROBLEMS)
    async def audit(
        _actor: Annotated[Actor, Depends(staff_actor)],
        limit: Annotated[int, Query(ge=1, le=1000, description="newest first")] = 200,
    ) -> dict[str, Any]:
        """The chain-of-custody record (staff): who ordered, loaded, opened, cancelled, and when."""
        return {"ok": True, "audit": [dict(row) for row in service.audit(limit)]}

    @app.get("/aruco", tags=["robot"], responses=PROBLEMS)
    async def aruco(
        request: HttpRequest,
        bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_scheme)],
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
        _camera_or_staff(ctx, request, token or token_of(request, bearer))
        if not 0 <= marker_id <= MAX_MARKER_ID:
            raise ApiError(400, f"id must be a marker id 0-{MAX_MARKER_ID} (DICT_4X4_250), got {marker_id}")
        if bearing is not None and range_m is None:
            raise ApiError(400, "bearing needs range: send both, or the id alone")
        detection = Detection(
            marker_id, range_m, None if bearing is None else math.radians(bearing),
            None if yaw is None else math.radians(yaw),
        )
        result = _accepted(await service.detection(detection))
        return {"ok": True, **result.data}


def _camera_or_staff(ctx: WebContext, request: HttpRequest, token: str | None) -> Actor:
    """Staff, or the camera by its token; a wrong token counts against this client only."""
    refusal = "GET /aruco: log in as staff, or send the camera token (`rdbot users camera-token`)"
    session = ctx.session(token)
    if session is not None:
        if is_staff(session.actor):
            return session.actor
        raise ApiError(401, refusal)  # a patient's session: not a guess at the camera token
    keys = [camera_key(request)]
    rate_check(ctx, keys)
    if token and ctx.accounts.verify_camera(token):
        return Actor(Role.SYSTEM, "camera")
    if token:
        ctx.limiter.failed(keys, ctx.clock())
    raise ApiError(401, refusal)


def _accepted(result: SubmitResult) -> SubmitResult:
    if not result.ok:
        raise ApiError(409, result.error or "the robot refused the request")
    return result
