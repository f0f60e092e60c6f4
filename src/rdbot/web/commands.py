"""Dashboard commands (WebSocket messages and their HTTP twins) checked and turned into brain Requests."""

from __future__ import annotations

import enum
import re
import secrets
from collections.abc import Mapping, Sequence
from typing import Any

from rdbot.brain.api import Actor, Request, Role
from rdbot.web.echo import quoted

KEYPAD_KEYS = "0123456789ABCD*#"
ORDER_ID_PATTERN = "[A-Za-z0-9._-]{1,40}"
"""What an order id may be (the API's schema states it too)."""
_ORDER_ID_RE = re.compile(ORDER_ID_PATTERN)


class Command(enum.StrEnum):
    """What a dashboard may ask of the robot (SPEC §5 names)."""

    NEW_ORDER = "new_order"
    KITCHEN_LOADED = "kitchen_loaded"
    ORDER_CANCELLED = "order_cancelled"
    KEYPAD = "keypad"
    UNLOCK_KEYPAD = "unlock_keypad"


_ALLOWED: Mapping[Command, frozenset[Role]] = {
    Command.NEW_ORDER: frozenset({Role.STAFF}),
    Command.KITCHEN_LOADED: frozenset({Role.STAFF}),
    Command.ORDER_CANCELLED: frozenset({Role.STAFF}),
    Command.UNLOCK_KEYPAD: frozenset({Role.STAFF}),
    Command.KEYPAD: frozenset({Role.STAFF, Role.PATIENT}),
}


class CommandError(ValueError):
    """A command refused before it reaches the brain; `status` is the HTTP status that fits."""

    def __init__(self, msg: str, status: int = 400):
        super().__init__(msg)
        self.msg = msg
        self.status = status


def new_order_id() -> str:
    """A fresh order id for orders sent without one."""
    return "o-" + secrets.token_hex(4)


def parse_command(
    actor: Actor, payload: Mapping[str, Any], rooms: Sequence[str], simulation: bool
) -> Request:
    """The Request for a dashboard message `{"action": ..., ...}`, or CommandError saying what is wrong.

    new_order takes `order: {id?, room}` (or `room` and `id` beside `action`); order_cancelled `id`;
    keypad `key` (one of 0-9 A-D * #, in simulation only: on the robot the physical keypad is used).
    """
    name = payload.get("action")
    try:
        command = Command(name)
    except ValueError:
        expected = ", ".join(c.value for c in Command)
        raise CommandError(f"unknown action {quoted(name)}; expected one of: {expected}") from None
    if actor.role not in _ALLOWED[command]:
        raise CommandError(f"{command.value}: not allowed for a {actor.role.value}", status=403)
    if command is Command.NEW_ORDER:
        order = payload.get("order", payload)
        if not isinstance(order, Mapping):
            raise CommandError("new_order: `order` must be an object {id, room}")
        return Request(command.value, actor, {"order": _order_fields(order, rooms)})
    if command is Command.ORDER_CANCELLED:
        return Request(command.value, actor, {"id": order_id(payload.get("id"), "order_cancelled")})
    if command is Command.KEYPAD:
        if not simulation:
            raise CommandError("keypad: the virtual keypad exists only in simulation", status=403)
        key = payload.get("key")
        if not isinstance(key, str) or len(key) != 1 or key not in KEYPAD_KEYS:
            raise CommandError(f"keypad: `key` must be one of {' '.join(KEYPAD_KEYS)}, got {quoted(key)}")
        return Request(command.value, actor, {"key": key})
    return Request(command.value, actor, {})


def order_id(value: Any, what: str) -> str:
    """`value` as an order id (1-40 letters, digits, '.', '_', '-'; integers accepted)."""
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if not isinstance(value, str) or not _ORDER_ID_RE.fullmatch(value):
        raise CommandError(f"{what}: `id` must be 1-40 letters, digits, '.', '_' or '-', got {quoted(value)}")
    return value


def _order_fields(order: Mapping[str, Any], rooms: Sequence[str]) -> dict[str, str]:
    room = order.get("room")
    if not isinstance(room, str) or room not in rooms:
        raise CommandError(f"new_order: unknown room {quoted(room)}; the rooms are {', '.join(rooms)}")
    raw_id = order.get("id")
    return {"id": new_order_id() if raw_id in (None, "") else order_id(raw_id, "new_order"), "room": room}
