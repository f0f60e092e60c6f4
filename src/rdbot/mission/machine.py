"""The mission state machine (SPEC §4), sans-I/O: requests and robot facts in, an `Outcome` out."""

from __future__ import annotations

import secrets
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import partial
from typing import Any

from rdbot.brain.api import SYSTEM, Actor, Message, Record, Request, Role
from rdbot.mission.config import MissionConfig
from rdbot.mission.keypad import Keypad, Press, draw_code, parse_key
from rdbot.mission.model import (
    MOVING_STATES,
    AuditEvent,
    MissionState,
    Order,
    OrderStatus,
    SavedMission,
)
from rdbot.mission.outcome import NOTHING, Outcome
from rdbot.protocol import BATTERY_UNKNOWN, Action, Command

_S = MissionState

# LCD message ids (SPEC §1)
LCD_CODE_OK, LCD_CODE_WRONG, LCD_ENTER_CODE, LCD_READY, LCD_BATTERY_LOW, LCD_STARS = 1, 2, 3, 4, 7, 100

_ORDER_STATES = {
    _S.GOING_TO_KITCHEN: OrderStatus.ACTIVE,
    _S.WAITING_LOADING: OrderStatus.ACTIVE,
    _S.GOING_TO_ROOM: OrderStatus.LOADED,
    _S.WAITING_DELIVERY: OrderStatus.LOADED,
}
_STAFF_ROLES = frozenset({Role.STAFF, Role.SYSTEM})
_MAX_ID_LENGTH = 64


class _Refused(Exception):
    """A request that changes nothing; `action` is the message that tells the requester why."""

    def __init__(self, reason: str, action: str = "error") -> None:
        super().__init__(reason)
        self.action = action


class _Effects:
    """What the input being handled has produced so far."""

    def __init__(self, now: float) -> None:
        self.now = now
        self.messages: list[Message] = []
        self.orders: dict[str, Order] = {}
        self.audit: list[Record] = []
        self.commands: list[Command] = []
        self.state_changed = False


class MissionMachine:
    """Orders, the queue, codes and the keypad: one instance per robot.

    `site_rooms` maps a room name ("F-024") to its marker id, or to several (a room with two
    doors: the first is driven to, any of them confirms arrival). `code_source` draws a delivery
    code (default: `secrets`, `config.code_digits` digits). Motion is not commanded here:
    `destination` says where the pilot should drive now (None: hold still).
    """

    def __init__(
        self,
        site_rooms: Mapping[str, int | Sequence[int]],
        config: MissionConfig | None = None,
        code_source: Callable[[], str] | None = None,
    ) -> None:
        self._config = config or MissionConfig()
        self._rooms = _check_rooms(site_rooms)
        self._draw = code_source or partial(draw_code, self._config.code_digits)
        self._state = _S.MISSION_IDLE
        self._current: Order | None = None
        self._queue: deque[Order] = deque()
        self._known: set[str] = set()
        self._keypad: Keypad | None = None
        self._returning_tray: str | None = None
        self._tray: bool | None = None
        self._battery: int | None = None
        self._leg_since: float | None = None
        self._reassert_at = 0.0  # when the door's hatch command is next sent again
        self._run = secrets.token_hex(4)
        self._seq = 0
        self._fx = _Effects(0.0)
        self._last_row = self.saved().mission_row()

    # ------------------------------------------------------------------ what the brain reads

    @property
    def state(self) -> MissionState:
        """The current mission state."""
        return self._state

    @property
    def current_order(self) -> Order | None:
        """The order being served (active or loaded), if any."""
        return self._current

    @property
    def queue(self) -> tuple[Order, ...]:
        """Orders waiting, first to start first."""
        return tuple(self._queue)

    @property
    def destination(self) -> int | None:
        """The marker id to drive to now, or None: hold still."""
        if self._state is _S.GOING_TO_KITCHEN:
            return self._config.kitchen_marker
        if self._state is _S.GOING_TO_ROOM and self._current is not None:
            return self._rooms[self._current.room][0]
        if self._state is _S.RETURNING_HOME:
            return self._config.home_marker
        return None

    def saved(self) -> SavedMission:
        """What a restart must restore (the store rebuilds the same value from its rows)."""
        return SavedMission(
            state=self._state,
            current=self._current,
            queue=tuple(self._queue),
            known_ids=frozenset(self._known),
            keypad_failures=self._keypad.failures if self._keypad else 0,
            keypad_locked=bool(self._keypad and self._keypad.locked),
            returning_tray=self._returning_tray,
        )

    def status(self) -> dict[str, Any]:
        """A JSON-able snapshot for staff (codes excluded)."""
        return {
            "state": str(self._state),
            "destination": self.destination,
            "order": self._current.summary() if self._current else None,
            "queue": [order.summary() for order in self._queue],
            "keypad_locked": bool(self._keypad and self._keypad.locked),
            "keypad_failures": self._keypad.failures if self._keypad else 0,
            "tray": self._tray,
            "battery": self._battery,
            "returning_tray": self._returning_tray,
        }

    # ------------------------------------------------------------------ inputs

    def request(self, req: Request, now: float) -> Outcome:
        """A staff or patient action: new_order, kitchen_loaded, order_cancelled, keypad, unlock_keypad."""
        self._fx = _Effects(now)
        handler = _REQUESTS.get(req.action)
        try:
            if handler is None:
                raise _Refused(f"unknown action {req.action!r}: expected one of {sorted(_REQUESTS)}")
            if not isinstance(req.fields, Mapping):
                raise _Refused(f"{req.action}: the request's fields must be an object, got {req.fields!r}")
            handler(self, req)
        except _Refused as refusal:
            return _refusal(req, str(refusal), refusal.action)
        return self._finish()

    def arrived(self, marker_id: int, now: float) -> Outcome:
        """A marker was detected; it confirms arrival when it is the current leg's target."""
        state, current = self._state, self._current
        if state is _S.GOING_TO_KITCHEN and marker_id == self._config.kitchen_marker:
            self._fx = _Effects(now)
            self._audit(AuditEvent.ARRIVED, current, detail=f"kitchen (marker {marker_id})")
            self._set_state(_S.WAITING_LOADING)
            self._command(Action.LCD_MSG, LCD_READY)
        elif state is _S.GOING_TO_ROOM and current is not None and marker_id in self._rooms[current.room]:
            self._fx = _Effects(now)
            self._audit(AuditEvent.ARRIVED, current, detail=f"room {current.room} (marker {marker_id})")
            self._set_state(_S.WAITING_DELIVERY)
            self._keypad = self._new_keypad(current)
            self._command(Action.UNLOCK, int(current.code or 0))
            self._reassert_at = self._fx.now + self._config.reassert_s
            self._command(Action.LCD_MSG, LCD_ENTER_CODE)
        elif state is _S.RETURNING_HOME and marker_id in self._config.home_markers:
            self._fx = _Effects(now)
            self._audit(AuditEvent.ARRIVED, None, detail=f"home (marker {marker_id})")
            self._arrive_home()
        else:
            return NOTHING
        return self._finish()

    def reached_without_marker(self, now: float) -> Outcome:
        """The pilot reached the goal by odometry alone: staff are told; arrival still needs the marker."""
        if self._state not in MOVING_STATES:
            return NOTHING
        self._fx = _Effects(now)
        self._alert(
            f"reached the goal of {self._state} by odometry but marker {self.destination} was not seen:"
            " waiting for the marker to confirm arrival",
            self._current,
        )
        return self._finish()

    def hatch_opened(self, now: float) -> Outcome:
        """Event 2: the tray was taken after unlock. Repeats and events outside a delivery do nothing."""
        current = self._current
        if self._state is not _S.WAITING_DELIVERY or current is None:
            return NOTHING
        self._fx = _Effects(now)
        if current.opened_by is None:
            self._audit(AuditEvent.HATCH_OPENED, current, detail="before any right code")
            self._alert(f"the hatch was opened at room {current.room} without the right code", current)
        else:
            self._audit(AuditEvent.HATCH_OPENED, current)
        self._put(replace(current, status=OrderStatus.DELIVERED, code=None, ended_by=SYSTEM.name))
        self._audit(AuditEvent.DELIVERED, current)
        delivered = self._fx.orders[current.id]
        self._fx.messages.append(
            Message("delivery_confirmed", {"order": delivered.summary()}, room=current.room)
        )
        self._command(Action.CLOSE_SERVO)
        self._current = None
        self._keypad = None
        self._leave(_S.RETURNING_HOME)
        return self._finish()

    def tray(self, present: bool, now: float) -> Outcome:
        """The payload button's reading; a tray that vanishes while it should be aboard alerts staff.

        At the door after the right code, the tray leaving is the delivery itself: it counts as
        event 2 (the base's event may have been lost on the wire; the two are handled alike).
        """
        before, self._tray = self._tray, present
        current = self._current
        opened = self._state is _S.WAITING_DELIVERY and current is not None and current.opened_by is not None
        if not present and before is True and opened:
            return self.hatch_opened(now)
        if present or before is False or not self._tray_expected():
            return NOTHING
        self._fx = _Effects(now)
        order_id = self._current.id if self._current else self._returning_tray
        text = f"the tray of order {order_id} vanished during {self._state}: check the robot"
        self._alert(text, self._current)
        return self._finish()

    def battery(self, pct: int | None, now: float) -> Outcome:
        """The battery reading (None or 255: unknown, which never blocks a mission)."""
        if pct is None or pct == BATTERY_UNKNOWN:
            self._battery = None
            return NOTHING
        if isinstance(pct, bool) or not isinstance(pct, int) or not 0 <= pct <= 100:
            return Outcome(error=f"battery must be a percentage 0..100 or {BATTERY_UNKNOWN}, got {pct!r}")
        self._battery = pct
        config = self._config
        if self._state is _S.MISSION_IDLE and pct < config.battery_low_pct:
            self._fx = _Effects(now)
            self._charge()
        elif self._state is _S.NEEDS_CHARGE and pct >= config.battery_charged_pct:
            self._fx = _Effects(now)
            self._set_state(_S.MISSION_IDLE)
            self._command(Action.LCD_MSG, LCD_READY)
            self._start_next()
        elif self._state in (_S.GOING_TO_KITCHEN, _S.GOING_TO_ROOM) and pct < config.battery_critical_pct:
            self._fx = _Effects(now)
            reason = f"battery {pct} % fell below the critical {config.battery_critical_pct} %"
            self._end_current(OrderStatus.FAILED, SYSTEM, reason)
        else:
            return NOTHING
        return self._finish()

    def tick(self, now: float) -> Outcome:
        """Time passes: keypad lockouts end, legs that take too long fail, the door's hatch command repeats.

        The command packet has no checksum, so a lost or garbled UNLOCK or OPEN_SERVO must not strand
        a delivery: at the door, the command that puts the base where it should be is sent again every
        `reassert_s` for as long as the door wait lasts (the base takes a repeat as a no-op). The
        brain's `Repeater` covers a single lost packet of any mission command at once; this covers a
        line that stays bad for longer.
        """
        keypad_due = self._keypad is not None and self._keypad.expired(now)
        leg_due = (
            self._state in MOVING_STATES
            and self._leg_since is not None
            and now - self._leg_since >= self._config.leg_timeout_s
        )
        door_due = self._state is _S.WAITING_DELIVERY and now >= self._reassert_at
        if not (keypad_due or leg_due or door_due):
            return NOTHING
        self._fx = _Effects(now)
        if keypad_due:
            self._unlock_keypad(SYSTEM, "the lockout time is over")
        if leg_due:
            self._leg_timed_out()
        if door_due:
            self._reassert_at = now + self._config.reassert_s
            self._door_command()
        return self._finish()

    def _door_command(self) -> None:
        """At the door: UNLOCK(code), and once the right code is in, OPEN_SERVO, until the tray is taken."""
        current = self._current
        if current is None:
            return
        self._command(Action.UNLOCK, int(current.code or 0))
        if current.opened_by is not None:
            self._command(Action.OPEN_SERVO)

    def restore(self, saved: SavedMission, now: float) -> Outcome:
        """Resume after a restart (docs/missions.md, "Restart"); only on a machine that has done nothing."""
        if self._known or self._state is not _S.MISSION_IDLE:
            raise ValueError("restore() takes a fresh MissionMachine: this one has already handled orders")
        _check_saved(saved, self._rooms)
        self._fx = _Effects(now)
        self._state = saved.state
        self._current = saved.current
        self._queue = deque(saved.queue)
        self._known = set(saved.known_ids)
        self._returning_tray = saved.returning_tray
        self._last_row = saved.mission_row()
        self._fx.state_changed = True
        self._audit(AuditEvent.RESUMED, saved.current, detail=f"restarted in {saved.state}")
        self._resume_effects(saved, now)
        return self._finish()

    # ------------------------------------------------------------------ requests

    def _new_order(self, req: Request) -> None:
        _require_staff(req)
        order = req.fields.get("order")
        if not isinstance(order, Mapping):
            raise _Refused("new_order needs field 'order': an object with 'id' and 'room'")
        order_id = _order_id(order.get("id"), "new_order: order.id")
        room = order.get("room")
        if not isinstance(room, str) or room not in self._rooms:
            rooms = sorted(self._rooms)
            shown = ", ".join(rooms[:12]) + (", ..." if len(rooms) > 12 else "")
            raise _Refused(f"new_order: unknown room {room!r}; this site's rooms are {shown}")
        if order_id in self._known:
            raise _Refused(f"new_order: order id {order_id!r} is already used; give each order a new id")
        busy = self._state is not _S.MISSION_IDLE
        if busy and len(self._queue) >= self._config.queue_limit:
            raise _Refused(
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
        self._audit(AuditEvent.CREATED, new, req.actor, detail=f"room {room}")
        code_data = {"id": order_id, "room": room, "code": code}
        self._fx.messages.append(Message("order_code", code_data, room=room))
        if busy:
            self._queue.append(self._put(new))
            self._audit(AuditEvent.QUEUED, new, detail=f"position {len(self._queue)}")
            self._fx.messages.append(
                Message("order_queued", {"order": new.summary(), "position": len(self._queue)}, room=room)
            )
        else:
            self._start(new)

    def _kitchen_loaded(self, req: Request) -> None:
        _require_staff(req)
        current = self._current
        if self._state is not _S.WAITING_LOADING or current is None:
            raise _Refused(f"kitchen_loaded refused: the robot is {self._state}, not WAITING_LOADING")
        if "id" in req.fields and _order_id(req.fields["id"], "kitchen_loaded: id") != current.id:
            raise _Refused(
                f"kitchen_loaded refused: the robot is waiting for order {current.id!r},"
                f" not {req.fields['id']!r}"
            )
        if self._tray is None:
            raise _Refused(
                "kitchen_loaded refused: the tray button has not been read yet; wait for telemetry"
            )
        if not self._tray:
            raise _Refused(
                "kitchen_loaded refused: the tray button reads 0 (no tray):"
                " put the tray on the robot, then confirm"
            )
        self._current = self._put(replace(current, status=OrderStatus.LOADED, loaded_by=req.actor.name))
        self._audit(AuditEvent.LOADED, current, req.actor)
        self._command(Action.CLOSE_SERVO)
        self._leave(_S.GOING_TO_ROOM)

    def _order_cancelled(self, req: Request) -> None:
        _require_staff(req)
        order_id = _order_id(req.fields.get("id"), "order_cancelled: id")
        why = req.fields.get("reason")
        reason = f"cancelled by {req.actor.name}" + (f": {why}" if isinstance(why, str) and why else "")
        if self._current is not None and self._current.id == order_id:
            self._end_current(OrderStatus.CANCELLED, req.actor, reason)
            return
        queued = next((order for order in self._queue if order.id == order_id), None)
        if queued is None:
            known = order_id in self._known
            raise _Refused(
                f"order_cancelled refused: order {order_id!r} is already closed"
                " (delivered, cancelled or failed)"
                if known
                else f"order_cancelled refused: there is no order {order_id!r}"
            )
        self._queue.remove(queued)
        self._put(
            replace(queued, status=OrderStatus.CANCELLED, code=None, ended_by=req.actor.name, reason=reason)
        )
        self._audit(AuditEvent.CANCELLED, queued, req.actor, detail=reason)

    def _keypad_key(self, req: Request) -> None:
        try:
            key = parse_key(req.fields.get("key"))
        except ValueError as exc:
            raise _Refused(str(exc)) from None
        current, keypad = self._current, self._keypad
        if self._state is not _S.WAITING_DELIVERY or current is None or keypad is None:
            raise _Refused(f"keypad refused: no delivery is waiting for a code (the robot is {self._state})")
        if req.actor.role is Role.PATIENT and req.actor.room != current.room:
            raise _Refused("keypad refused: the robot is delivering to another room")
        if current.opened_by is not None:
            raise _Refused("keypad refused: the code was already accepted; take the tray")
        result = keypad.press(key, self._fx.now)
        attempts = self._config.keypad_attempts
        if result.press is Press.REFUSED:
            raise _Refused(
                f"keypad refused: locked after {attempts} wrong codes; it unlocks"
                f" in {keypad.locked_until - self._fx.now:.0f} s or when staff unlock it"
            )
        if result.press in (Press.TYPED, Press.CLEARED):
            self._command(Action.LCD_MSG, LCD_STARS + result.typed)
        elif result.press is Press.RIGHT:
            self._audit(AuditEvent.CODE_ATTEMPT, current, req.actor, detail="right")
            self._current = self._put(replace(current, opened_by=req.actor.name))
            self._command(Action.LCD_MSG, LCD_CODE_OK)
            self._command(Action.OPEN_SERVO)
        elif result.press in (Press.WRONG, Press.LOCKED):
            detail = f"wrong ({result.failures} of {attempts})"
            self._audit(AuditEvent.CODE_ATTEMPT, current, req.actor, detail=detail)
            self._command(Action.LCD_MSG, LCD_CODE_WRONG)
            if result.press is Press.LOCKED:
                lockout = self._config.keypad_lockout_s
                self._audit(AuditEvent.KEYPAD_LOCKED, current, detail=f"for {lockout:.0f} s")
                self._alert(
                    f"keypad locked for {lockout:.0f} s after {attempts} wrong codes at room {current.room}"
                    " (staff may unlock it)",
                    current,
                )
            else:
                self._command(Action.LCD_MSG, LCD_ENTER_CODE)

    def _unlock_keypad_request(self, req: Request) -> None:
        _require_staff(req)
        if self._keypad is None or not self._keypad.locked:
            raise _Refused("unlock_keypad refused: the keypad is not locked")
        self._unlock_keypad(req.actor, f"unlocked by {req.actor.name}")

    # ------------------------------------------------------------------ transitions

    def _start(self, order: Order) -> None:
        self._current = self._put(replace(order, status=OrderStatus.ACTIVE))
        self._audit(AuditEvent.STARTED, order)
        self._leave(_S.GOING_TO_KITCHEN)

    def _start_next(self) -> None:
        if self._state is _S.MISSION_IDLE and self._queue:
            self._start(self._queue.popleft())

    def _leave(self, state: MissionState) -> None:
        """Set off on a moving leg: its timer starts now."""
        self._set_state(state)
        self._leg_since = self._fx.now

    def _charge(self) -> None:
        self._set_state(_S.NEEDS_CHARGE)
        self._command(Action.LCD_MSG, LCD_BATTERY_LOW)

    def _arrive_home(self) -> None:
        if self._returning_tray is not None:
            self._command(Action.UNLOCK, 0)  # the base opens its hatch only in delivery mode
            self._command(Action.OPEN_SERVO)
            self._audit(AuditEvent.TRAY_RETURNED, None, detail=f"order {self._returning_tray}")
            self._alert(
                f"the tray of cancelled order {self._returning_tray} is back home, hatch open: take it out"
            )
            self._returning_tray = None
        if self._battery is not None and self._battery < self._config.battery_low_pct:
            self._charge()
            return
        self._set_state(_S.MISSION_IDLE)
        self._command(Action.LCD_MSG, LCD_READY)
        self._start_next()

    def _end_current(self, status: OrderStatus, actor: Actor, reason: str) -> None:
        """Cancel or fail the current order in any state; a loaded tray stays locked and goes home."""
        current = self._current
        assert current is not None
        self._put(replace(current, status=status, code=None, ended_by=actor.name, reason=reason))
        event = AuditEvent.CANCELLED if status is OrderStatus.CANCELLED else AuditEvent.FAILED
        self._audit(event, current, actor, detail=reason)
        tray_aboard = current.status is OrderStatus.LOADED
        if self._state is _S.WAITING_DELIVERY:
            self._command(Action.CLOSE_SERVO)
            self._command(Action.LCD_MSG, LCD_READY)
        self._current = None
        self._keypad = None
        if tray_aboard:
            self._returning_tray = current.id
        tray_note = ": its tray stays locked aboard; unload it at the kitchen" if tray_aboard else ""
        self._alert(f"order {current.id} for room {current.room} {status}: {reason}{tray_note}", current)
        if self._state is _S.WAITING_LOADING and self._config.kitchen_is_home:
            self._arrive_home()
        else:
            self._leave(_S.RETURNING_HOME)

    def _leg_timed_out(self) -> None:
        timeout = self._config.leg_timeout_s
        if self._state is _S.RETURNING_HOME:
            self._alert(f"home (marker {self.destination}) not reached within {timeout:.0f} s: still trying")
            self._leg_since = self._fx.now
            return
        target = "the kitchen" if self._state is _S.GOING_TO_KITCHEN else f"room {self._current.room}"
        reason = f"timeout: {target} (marker {self.destination}) not reached in {timeout:.0f} s"
        self._end_current(OrderStatus.FAILED, SYSTEM, reason)

    def _unlock_keypad(self, actor: Actor, detail: str) -> None:
        assert self._keypad is not None
        self._keypad.unlock()
        self._audit(AuditEvent.KEYPAD_UNLOCKED, self._current, actor, detail=detail)
        self._command(Action.LCD_MSG, LCD_ENTER_CODE)

    def _resume_effects(self, saved: SavedMission, now: float) -> None:
        current = saved.current
        if saved.state in MOVING_STATES:
            self._leg_since = now
            self._alert(
                f"the brain restarted during {saved.state}: resuming toward marker {self.destination};"
                " the position is uncertain until the next marker",
                current,
            )
        elif saved.state is _S.WAITING_DELIVERY and current is not None:
            self._keypad = self._new_keypad(current, saved.keypad_failures)
            if saved.keypad_locked:
                self._keypad.lock(now)
            self._command(Action.UNLOCK, int(current.code or 0))
            if current.opened_by is not None:
                self._command(Action.OPEN_SERVO)
            else:
                self._command(Action.LCD_MSG, LCD_ENTER_CODE)
        elif saved.state is _S.NEEDS_CHARGE:
            self._command(Action.LCD_MSG, LCD_BATTERY_LOW)
        else:
            self._command(Action.LCD_MSG, LCD_READY)
            self._start_next()

    # ------------------------------------------------------------------ effects

    def _new_keypad(self, order: Order, failures: int = 0) -> Keypad:
        config = self._config
        return Keypad(order.code or "", config.keypad_attempts, config.keypad_lockout_s, failures)

    def _tray_expected(self) -> bool:
        if self._state is _S.GOING_TO_ROOM:
            return True
        if self._state is _S.WAITING_DELIVERY:
            return self._current is not None and self._current.opened_by is None
        return self._state is _S.RETURNING_HOME and self._returning_tray is not None

    def _set_state(self, state: MissionState) -> None:
        self._state = state
        self._fx.state_changed = True

    def _put(self, order: Order) -> Order:
        self._fx.orders[order.id] = order
        return order

    def _command(self, action: Action, arg: int = 0) -> None:
        self._fx.commands.append(Command(action, arg))

    def _audit(self, event: AuditEvent, order: Order | None, actor: Actor = SYSTEM, detail: str = "") -> None:
        self._seq += 1
        data = {
            "id": f"{self._run}-{self._seq}",
            "event": str(event),
            "order_id": order.id if order else None,
            "actor": actor.name,
            "role": str(actor.role),
            "detail": detail,
        }
        self._fx.audit.append(Record("audit", data, self._fx.now))

    def _alert(self, text: str, order: Order | None = None) -> None:
        self._audit(AuditEvent.ALERT, order, detail=text)
        data = {"msg": text, "order_id": order.id if order else None}
        self._fx.messages.append(Message("alert", data, staff_only=True))

    def _finish(self) -> Outcome:
        fx = self._fx
        records = [Record("order", order.as_row(), fx.now) for order in fx.orders.values()]
        records += fx.audit
        row = self.saved().mission_row()
        if row != self._last_row:
            records.append(Record("mission", row, fx.now))
            self._last_row = row
        messages = list(fx.messages)
        updates = dict(fx.orders)
        if fx.state_changed and self._current is not None:
            updates.setdefault(self._current.id, self._current)
        for order in updates.values():
            robot = str(self._state) if self._current is not None and order.id == self._current.id else None
            update = {"order": order.summary(), "state": robot}
            messages.append(Message("status_update", update, room=order.room))
        if fx.state_changed:
            messages.append(Message("robot_status", self._robot_status(), staff_only=True))
        return Outcome(tuple(messages), tuple(records), tuple(fx.commands))

    def _robot_status(self) -> dict[str, Any]:
        current = self._current
        return {
            "state": str(self._state),
            "order_id": current.id if current else None,
            "room": current.room if current else None,
            "destination": self.destination,
            "queue": [order.id for order in self._queue],
        }


_REQUESTS: dict[str, Callable[[MissionMachine, Request], None]] = {
    "new_order": MissionMachine._new_order,
    "kitchen_loaded": MissionMachine._kitchen_loaded,
    "order_cancelled": MissionMachine._order_cancelled,
    "keypad": MissionMachine._keypad_key,
    "unlock_keypad": MissionMachine._unlock_keypad_request,
}


def _refusal(req: Request, reason: str, action: str) -> Outcome:
    room = req.actor.room if req.actor.role is Role.PATIENT else None
    message = Message(action, {"request": req.action, "msg": reason}, room=room, staff_only=room is None)
    return Outcome(messages=(message,), error=reason)


def _require_staff(req: Request) -> None:
    if req.actor.role not in _STAFF_ROLES:
        raise _Refused(f"{req.action} refused: only staff may do this; a patient may use the keypad")


def _order_id(raw: object, what: str) -> str:
    if isinstance(raw, int) and not isinstance(raw, bool):
        raw = str(raw)
    if not isinstance(raw, str) or not raw.strip() or len(raw) > _MAX_ID_LENGTH:
        raise _Refused(f"{what} must be a non-empty text of at most {_MAX_ID_LENGTH} characters, got {raw!r}")
    return raw


def _check_rooms(site_rooms: Mapping[str, int | Sequence[int]]) -> dict[str, tuple[int, ...]]:
    if not site_rooms:
        raise ValueError("site_rooms must name at least one room, e.g. {'F-024': 24}")
    rooms: dict[str, tuple[int, ...]] = {}
    for room, markers in site_rooms.items():
        ids = (markers,) if isinstance(markers, int) else tuple(markers)
        if not isinstance(room, str) or not room or not ids:
            raise ValueError(f"site_rooms: each room needs a name and a marker id, got {room!r}: {markers!r}")
        for marker in ids:
            if isinstance(marker, bool) or not isinstance(marker, int) or not 0 <= marker <= 249:
                raise ValueError(f"site_rooms: room {room!r} has marker {marker!r}; marker ids are 0..249")
        rooms[room] = ids
    return rooms


def _check_saved(saved: SavedMission, rooms: Mapping[str, tuple[int, ...]]) -> None:
    expected = _ORDER_STATES.get(saved.state)
    current = saved.current
    if expected is None and current is not None:
        raise ValueError(f"a saved {saved.state} mission has no current order, got order {current.id!r}")
    if expected is not None and (current is None or current.status is not expected):
        found = f"order {current.id!r} {current.status}" if current else "no order"
        raise ValueError(f"a saved {saved.state} mission needs its order {expected}, got {found}")
    for order in (*saved.queue, *([current] if current else [])):
        if order.room not in rooms:
            raise ValueError(
                f"saved order {order.id!r} is for room {order.room!r}, which this site does not have:"
                " restore the site's room or cancel the order in the store"
            )
