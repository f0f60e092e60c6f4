"""Dashboard commands (WebSocket messages and their HTTP twins) checked and turned into brain Requests."""

from __future__ import annotations

import secrets
from collections.abc import Mapping, Sequence
from typing import Any

from rdbot import vocab
from rdbot.vocab import Actor, Request, quoted
from rdbot.vocab import RequestKind as Command  # what a dashboard may ask of the robot (SPEC §5 names)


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
    try:
        vocab.role_may(actor.role, command)
    except vocab.VocabError as exc:
        raise CommandError(str(exc), status=403) from None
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
        return Request(command.value, actor, {"key": _checked(vocab.keypad_key, payload.get("key"))})
    return Request(command.value, actor, {})


def order_id(value: Any, what: str) -> str:
    """`value` as an order id (`rdbot.vocab.order_id`: 1-40 letters, digits, '.', '_', '-')."""
    return _checked(vocab.order_id, value, what)


def _order_fields(order: Mapping[str, Any], rooms: Sequence[str]) -> dict[str, str]:
    room = _checked(vocab.room_name, order.get("room"), rooms, "new_order")
    raw_id = order.get("id")
    return {"id": new_order_id() if raw_id in (None, "") else order_id(raw_id, "new_order"), "room": room}


def _checked(validator: Any, *args: Any) -> Any:
    """`validator(*args)`, its VocabError a CommandError (400)."""
    try:
        return validator(*args)
    except vocab.VocabError as exc:
        raise CommandError(str(exc)) from None
