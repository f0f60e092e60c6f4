"""The robot's routes: /health, /status, /orders, /audit, and /aruco (a marker seen by the phone camera)."""

from typing import Annotated, Any, Literal

from fastapi import Depends, FastAPI, Path, Query
from fastapi import Request as HttpRequest
from fastapi.security import HTTPAuthorizationCredentials
from pydantic import BaseModel, ConfigDict, Field, create_model

from rdbot.geometry import Detection
from rdbot.sites import MAX_MARKER_ID
from rdbot.vocab import ORDER_ID_PATTERN, Actor, quoted
from rdbot.web.auth import auth_dependencies, bearer_scheme, camera_or_staff, token_of
from rdbot.web.commands import parse_command
from rdbot.web.context import WebContext
from rdbot.web.problems import PROBLEMS, ApiError
from rdbot.web.service import SubmitResult
from rdbot.web.views import is_staff, orders_for

_OPTIONAL_ID = f"^({ORDER_ID_PATTERN})?$"  # an empty id is drawn, like an absent one


def order_model(rooms: list[str]) -> type[BaseModel]:
    """The body of POST /orders for a site with `rooms`: exactly what the robot accepts, no other field."""
    return create_model(
        "OrderIn",
        __config__=ConfigDict(extra="forbid"),
        __doc__="A new delivery: the room, and optionally the order's id (one is drawn when absent).",
        room=(Literal[tuple(rooms)], Field(examples=rooms[:1])),
        id=(str | None, Field(default=None, pattern=_OPTIONAL_ID, examples=["o-1"])),
    )


def add_robot_routes(app: FastAPI, ctx: WebContext) -> None:
    """Add /health, /status, /orders, /orders/{id}, /audit and /aruco."""
    current_actor, staff_actor = auth_dependencies(ctx)
    service = ctx.service
    rooms = service.site_map.room_names()
    OrderIn = order_model(list(rooms))  # noqa: N806 - a model class, built for this site's rooms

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
    async def create_order(
        order: OrderIn,  # type: ignore[valid-type]
        actor: Annotated[Actor, Depends(staff_actor)],
    ) -> dict[str, Any]:
        """Order a delivery to a room (staff); 409 when the robot refuses (queue full, duplicate id...)."""
        payload = {"action": "new_order", "order": order.model_dump()}  # type: ignore[attr-defined]
        request = parse_command(actor, payload, rooms, service.simulation)
        result = _accepted(await service.submit(request))
        return {"ok": True, "order": dict(result.data.get("order", request.fields["order"]))}

    @app.delete("/orders/{order_id}", tags=["orders"], responses=PROBLEMS)
    async def cancel_order(
        order_id: Annotated[str, Path(pattern=f"^{ORDER_ID_PATTERN}$", description="the order's id")],
        actor: Annotated[Actor, Depends(staff_actor)],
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
        marker_id: Annotated[int, Query(alias="id", ge=0, le=MAX_MARKER_ID,
                                        description="marker id, 0-249 (DICT_4X4_250)")],
        range_m: Annotated[float | None, Query(alias="range", gt=0, allow_inf_nan=False,
                                               description="camera-to-marker distance, metres; "
                                               "with `bearing` or not at all")] = None,
        bearing: Annotated[float | None, Query(ge=-180, le=180, allow_inf_nan=False,
                                               description="marker direction from the heading, "
                                               "degrees, clockwise; with `range` or not at all")] = None,
        yaw: Annotated[float | None, Query(ge=-180, le=180, allow_inf_nan=False,
                                           description="marker's turn seen by the camera, degrees")] = None,
        token: Annotated[str | None, Query(description="the camera token (or send it as Bearer)")] = None,
    ) -> dict[str, Any]:
        """A marker seen by the phone camera. Callers: staff, or the camera with its token.

        `range` and `bearing` come together (a position fix needs both) or not at all: one alone is a 400.
        """
        camera_or_staff(ctx, request, token or token_of(request, bearer))
        if (bearing is None) != (range_m is None):
            raise ApiError(400, "range and bearing come together: send both, or the id alone")
        result = _accepted(await service.detection(Detection.from_degrees(marker_id, range_m, bearing, yaw)))
        return {"ok": True, **result.data}


def _accepted(result: SubmitResult) -> SubmitResult:
    if not result.ok:
        raise ApiError(409, result.error or "the robot refused the request")
    return result
