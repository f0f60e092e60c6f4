"""Staff and patient requests to the mission: checked, refused with a reason, or turned into triggers."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import replace

from rdbot import vocab
from rdbot.mission.config import MissionConfig
from rdbot.mission.effects import Effects, refusal
from rdbot.mission.keypad import Keypad, Press
from rdbot.mission.model import AuditEvent, MissionState, Order, OrderStatus
from rdbot.mission.outcome import Outcome
from rdbot.mission.table import Trigger
from rdbot.protocol import Action, LcdMessage
from rdbot.vocab import Actor, Request, RequestKind, Role, VocabError

_S = MissionState


class Refused(Exception):
    """A request that changes nothing; `action` is the message that tells the requester why."""

    def __init__(self, reason: str, action: str = "error") -> None:
        super().__init__(reason)
        self.action = action


class Requests:
    """The request half of `MissionMachine`: one handler per request action (see `REQUESTS`)."""

    _config: MissionConfig
    _rooms: dict[str, tuple[int, ...]]
    _state: MissionState
    _current: Order | None
    _queue: deque[Order]
    _known: set[str]
    _keypad: Keypad | None
    _tray: bool | None
    _fx: Effects
    _draw: Callable[[], str]
    _fire: Callable[[Trigger], None]
    _start: Callable[[Order], None]
    _end_current: Callable[[OrderStatus, Actor, str, Trigger], None]
    _unlock_keypad: Callable[[Actor, str], None]
    _effects: Callable[[float], Effects]
    _finish: Callable[[], Outcome]

    def request(self, req: Request, now: float) -> Outcome:
        """A staff or patient action: new_order, kitchen_loaded, order_cancelled, keypad, unlock_keypad."""
        self._fx = self._effects(now)
        handler = REQUESTS.get(req.action) if isinstance(req.action, str) else None
        try:
            if handler is None:
                raise Refused(f"unknown action {req.action!r}: expected one of {sorted(map(str, REQUESTS))}")
            if not isinstance(req.fields, Mapping):
                raise Refused(f"{req.action}: the request's fields must be an object, got {req.fields!r}")
            vocab.role_may(req.actor.role, RequestKind(req.action))
            handler(self, req)
        except Refused as refused:
            return refusal(req, str(refused), refused.action)
        except VocabError as refused:
            return refusal(req, str(refused), "error")
        return self._finish()

    def _new_order(self, req: Request) -> None:
        order = req.fields.get("order")
        if not isinstance(order, Mapping):
            raise Refused("new_order needs field 'order': an object with 'id' and 'room'")
        order_id = vocab.order_id(order.get("id"), "new_order")
        room = vocab.room_name(order.get("room"), self._rooms, "new_order")
        if order_id in self._known:
            raise Refused(f"new_order: order id {order_id!r} is already used; give each order a new id")
        busy = self._state is not _S.MISSION_IDLE
        if busy and len(self._queue) >= self._config.queue_limit:
            raise Refused(
                f"the robot is busy and its queue is full ({self._config.queue_limit} orders waiting):"
                " order again after the next delivery",
                "robot_busy",
            )
        code = self._draw()
        if len(code) != self._config.code_digits or not code.isdigit():
            digits = self._config.code_digits
            raise ValueError(f"code_source must return {digits} decimal digits, got {code!r}")
        self._known.add(order_id)
        new = Order(order_id, room, OrderStatus.QUEUED, created_by=req.actor.name, code=code)
        self._fx.audit(AuditEvent.CREATED, new, req.actor, detail=f"room {room}")
        self._fx.message("order_code", {"id": order_id, "room": room, "code": code}, room=room)
        if busy:
            self._queue.append(self._fx.put(new))
            self._fx.audit(AuditEvent.QUEUED, new, detail=f"position {len(self._queue)}")
            self._fx.message(
                "order_queued", {"order": new.summary(), "position": len(self._queue)}, room=room
            )
        else:
            self._start(new)

    def _kitchen_loaded(self, req: Request) -> None:
        current = self._current
        if self._state not in (_S.WAITING_LOADING, _S.HELD) or current is None:
            raise Refused(f"kitchen_loaded refused: the robot is {self._state}, not WAITING_LOADING or HELD")
        if "id" in req.fields and vocab.order_id(req.fields["id"], "kitchen_loaded") != current.id:
            raise Refused(
                f"kitchen_loaded refused: the robot is waiting for order {current.id!r},"
                f" not {req.fields['id']!r}"
            )
        if self._tray is None:
            raise Refused("kitchen_loaded refused: the tray button has not been read yet; wait for telemetry")
        if not self._tray:
            raise Refused(
                "kitchen_loaded refused: the tray button reads 0 (no tray):"
                " put the tray on the robot, then confirm"
            )
        self._current = self._fx.put(replace(current, status=OrderStatus.LOADED, loaded_by=req.actor.name))
        detail = "again, after its tray went missing" if self._state is _S.HELD else ""
        self._fx.audit(AuditEvent.LOADED, current, req.actor, detail=detail)
        self._fire(Trigger.KITCHEN_LOADED)

    def _order_cancelled(self, req: Request) -> None:
        order_id = vocab.order_id(req.fields.get("id"), "order_cancelled")
        why = req.fields.get("reason")
        reason = f"cancelled by {req.actor.name}" + (f": {why}" if isinstance(why, str) and why else "")
        if self._current is not None and self._current.id == order_id:
            self._end_current(OrderStatus.CANCELLED, req.actor, reason, Trigger.CANCEL)
            return
        queued = next((order for order in self._queue if order.id == order_id), None)
        if queued is None:
            known = order_id in self._known
            raise Refused(
                f"order_cancelled refused: order {order_id!r} is already closed"
                " (delivered, cancelled or failed)"
                if known
                else f"order_cancelled refused: there is no order {order_id!r}"
            )
        self._queue.remove(queued)
        self._fx.put(
            replace(queued, status=OrderStatus.CANCELLED, code=None, ended_by=req.actor.name, reason=reason)
        )
        self._fx.audit(AuditEvent.CANCELLED, queued, req.actor, detail=reason)

    def _keypad_key(self, req: Request) -> None:
        key = vocab.keypad_key(req.fields.get("key"))
        current, keypad = self._current, self._keypad
        if self._state is not _S.WAITING_DELIVERY or current is None or keypad is None:
            raise Refused(f"keypad refused: no delivery is waiting for a code (the robot is {self._state})")
        if req.actor.role is Role.PATIENT and req.actor.room != current.room:
            raise Refused("keypad refused: the robot is delivering to another room")
        if current.opened_by is not None:
            raise Refused("keypad refused: the code was already accepted; take the tray")
        result = keypad.press(key, self._fx.now)
        attempts = self._config.keypad_attempts
        if result.press is Press.REFUSED:
            raise Refused(
                f"keypad refused: locked after {attempts} wrong codes; it unlocks"
                f" in {keypad.locked_until - self._fx.now:.0f} s or when staff unlock it"
            )
        if result.press in (Press.TYPED, Press.CLEARED):
            self._fx.command(Action.LCD_MSG, LcdMessage.STARS + result.typed)
        elif result.press is Press.RIGHT:
            self._fx.audit(AuditEvent.CODE_ATTEMPT, current, req.actor, detail="right")
            self._current = self._fx.put(replace(current, opened_by=req.actor.name))
            self._fire(Trigger.RIGHT_CODE)
        elif result.press in (Press.WRONG, Press.LOCKED):
            detail = f"wrong ({result.failures} of {attempts})"
            self._fx.audit(AuditEvent.CODE_ATTEMPT, current, req.actor, detail=detail)
            self._fx.command(Action.LCD_MSG, LcdMessage.CODE_WRONG)
            if result.press is Press.LOCKED:
                lockout = self._config.keypad_lockout_s
                self._fx.audit(AuditEvent.KEYPAD_LOCKED, current, detail=f"for {lockout:.0f} s")
                self._fx.alert(
                    f"keypad locked for {lockout:.0f} s after {attempts} wrong codes at room {current.room}"
                    " (staff may unlock it)",
                    current,
                )
            else:
                self._fx.command(Action.LCD_MSG, LcdMessage.ENTER_CODE)

    def _unlock_keypad_request(self, req: Request) -> None:
        if self._keypad is None or not self._keypad.locked:
            raise Refused("unlock_keypad refused: the keypad is not locked")
        self._unlock_keypad(req.actor, f"unlocked by {req.actor.name}")


REQUESTS: dict[RequestKind, Callable[[Requests, Request], None]] = {
    RequestKind.NEW_ORDER: Requests._new_order,
    RequestKind.KITCHEN_LOADED: Requests._kitchen_loaded,
    RequestKind.ORDER_CANCELLED: Requests._order_cancelled,
    RequestKind.KEYPAD: Requests._keypad_key,
    RequestKind.UNLOCK_KEYPAD: Requests._unlock_keypad_request,
}
