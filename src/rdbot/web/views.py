"""What each role may see of the robot's state and orders: staff everything, a patient their own room."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from rdbot.vocab import Actor, Role
from rdbot.web.service import SiteMap

_PATIENT_ORDER_KEYS = ("id", "room", "status", "code", "created_at", "updated_at", "reason")
_PATIENT_LIVE_KEYS = ("state", "x", "y", "angle", "hatch", "eta_s")


def is_staff(actor: Actor) -> bool:
    """Staff (and the system) see and command everything."""
    return actor.role is not Role.PATIENT


def status_for(
    actor: Actor, snapshot: Mapping[str, Any], own_orders: Iterable[Mapping[str, Any]] = ()
) -> dict[str, Any]:
    """The /status body for `actor`: the whole snapshot for staff, a patient's own delivery otherwise.

    A patient sees the battery, their order (current or queued, with its place in the queue:
    0 = on its way now, and its code, taken from `own_orders`, their room's order rows) and, only
    while the robot serves their room, its state, position, hatch and ETA. Nothing of another
    room, nor the sensors, the path or the simulation's truth.
    """
    if is_staff(actor):
        return dict(snapshot)
    codes = {r.get("id"): r["code"] for r in own_orders if r.get("room") == actor.room and r.get("code")}
    current = snapshot.get("order")
    queue = list(snapshot.get("queue") or ())
    view: dict[str, Any] = {"room": actor.room, "battery": snapshot.get("battery"), "order": None}
    view["state"] = None
    candidates = [(0, current), *enumerate(queue, start=1)] if current else list(enumerate(queue, start=1))
    for position, order in candidates:
        if order.get("room") == actor.room:
            view["order"] = _patient_order({**order, "code": codes.get(order.get("id"))})
            view["queue_position"] = position
            if position == 0:
                view.update({k: snapshot.get(k) for k in _PATIENT_LIVE_KEYS})
            break
    return view


def orders_for(actor: Actor, orders: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The orders `actor` may see: all of them for staff, a patient's own room's otherwise."""
    if is_staff(actor):
        return [dict(order) for order in orders]
    return [_patient_order(order) for order in orders if order.get("room") == actor.room]


def map_info(site: SiteMap, image_scale: int) -> dict[str, Any]:
    """The floor plan's metadata: size, scales, markers and rooms (the `map_info` message, GET /map)."""
    rows, cols = site.walls.shape
    return {
        "name": site.name,
        "width_m": site.width_m,
        "height_m": site.height_m,
        "meters_per_pixel": site.meters_per_pixel,
        "image": {
            "url": "/map.png",
            "width": -(-cols // image_scale),
            "height": -(-rows // image_scale),
            "meters_per_pixel": site.meters_per_pixel * image_scale,
        },
        "kitchen_marker": site.kitchen_marker,
        "markers": [
            {"id": m.id, "x": m.x, "y": m.y, "theta": m.theta, "label": m.label} for m in site.markers
        ],
        "rooms": [{"name": r.name, "marker_id": r.marker_id} for r in site.rooms],
    }


def _patient_order(order: Mapping[str, Any]) -> dict[str, Any]:
    return {k: order[k] for k in _PATIENT_ORDER_KEYS if k in order}
