"""The mission state machine (SPEC §4), sans-I/O: requests and robot facts in, an `Outcome` out."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import partial
from typing import Any

from rdbot.chance import OS_CHANCE, Chance
from rdbot.mission.config import MissionConfig
from rdbot.mission.effects import AuditIds, Effects
from rdbot.mission.keypad import Keypad, draw_code
from rdbot.mission.model import (
    MOVING_STATES,
    AuditEvent,
    MissionState,
    Order,
    OrderStatus,
    SavedMission,
    site_rooms_checked,
)
from rdbot.mission.outcome import NOTHING, Outcome
from rdbot.mission.requests import Requests
from rdbot.mission.restart import Restart
from rdbot.mission.table import LCD_OF, Effect, Trigger, transition
from rdbot.protocol import BATTERY_UNKNOWN, Action, LcdMessage
from rdbot.vocab import SYSTEM, Actor

_S = MissionState


class MissionMachine(Requests, Restart):
    """Orders, the queue, codes and the keypad: one instance per robot.

    `site_rooms` maps a room name ("F-024") to its marker id, or to several (a room with two
    doors: the first is driven to, any of them confirms arrival). `code_source` draws a delivery
    code (default: `config.code_digits` digits from `chance`, which also draws the run's audit id
    prefix; the OS's cryptographic generator unless the shell gives another). Motion is not commanded here:
    `destination` says where the pilot should drive now (None: hold still).

    The state changes only in `_fire`, by a row of `rdbot.mission.table.TRANSITIONS`; the input
    handlers decide which trigger (if any) an input is, and do the order's own bookkeeping.
    """

    def __init__(
        self,
        site_rooms: Mapping[str, int | Sequence[int]],
        config: MissionConfig | None = None,
        code_source: Callable[[], str] | None = None,
        chance: Chance = OS_CHANCE,
    ) -> None:
        self._config = config or MissionConfig()
        self._rooms = site_rooms_checked(site_rooms)
        self._draw = code_source or partial(draw_code, self._config.code_digits, chance)
        self._state = _S.MISSION_IDLE
        self._current: Order | None = None
        self._queue: deque[Order] = deque()
        self._known: set[str] = set()
        self._keypad: Keypad | None = None
        self._returning_tray: str | None = None
        self._tray: bool | None = None
        self._battery: int | None = None
        self._leg_since: float | None = None
        self._resuming: SavedMission | None = None  # restored, waiting for the base's first tray reading
        self._reassert_at = 0.0  # when the door's hatch command is next sent again
        self._ids = AuditIds(chance.token_hex(4))
        self._fx = Effects(0.0, self._ids)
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
        if self._state is _S.GOING_TO_ROOM and self._current is not None and self._resuming is None:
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

    def arrived(self, marker_id: int, now: float) -> Outcome:
        """A marker was detected; it confirms arrival when it is the current leg's target."""
        if self._resuming is not None:  # restored: nothing counts before the base's first tray reading
            return NOTHING
        state, current = self._state, self._current
        if state is _S.GOING_TO_KITCHEN and marker_id == self._config.kitchen_marker:
            self._fx = self._effects(now)
            self._fx.audit(AuditEvent.ARRIVED, current, detail=f"kitchen (marker {marker_id})")
            self._fire(Trigger.KITCHEN_MARKER)
        elif state is _S.GOING_TO_ROOM and current is not None and marker_id in self._rooms[current.room]:
            self._fx = self._effects(now)
            self._fx.audit(AuditEvent.ARRIVED, current, detail=f"room {current.room} (marker {marker_id})")
            self._fire(Trigger.ROOM_MARKER)
        elif state is _S.RETURNING_HOME and marker_id in self._config.home_markers:
            self._fx = self._effects(now)
            self._fx.audit(AuditEvent.ARRIVED, None, detail=f"home (marker {marker_id})")
            self._home()
        else:
            return NOTHING
        return self._finish()

    def reached_without_marker(self, now: float) -> Outcome:
        """The pilot reached the goal by odometry alone: staff are told; arrival still needs the marker."""
        if self._state not in MOVING_STATES:
            return NOTHING
        self._fx = self._effects(now)
        self._fx.alert(
            f"reached the goal of {self._state} by odometry but marker {self.destination} was not seen:"
            " waiting for the marker to confirm arrival",
            self._current,
        )
        return self._finish()

    def hatch_opened(self, now: float) -> Outcome:
        """Event 2: the hatch opened and the tray was taken (repeats, and events elsewhere, do nothing)."""
        if self._state is not _S.WAITING_DELIVERY or self._current is None or self._resuming is not None:
            return NOTHING
        self._fx = self._effects(now)
        self._tray_left("event 2", aboard=self._tray is True)
        return self._finish()

    def _tray_left(self, evidence: str, aboard: bool) -> None:
        """At the door the tray left: a delivery only after the right code, with the tray seen aboard.

        A delivery is recorded on the whole sequence, each step an audit row: the right code
        (`code_attempt`), the hatch opened, the tray removed. Anything short of it holds the order.
        """
        current = self._current
        assert current is not None
        if current.opened_by is None or not aboard:
            why = "before any right code" if current.opened_by is None else "with no tray seen aboard"
            self._fx.audit(AuditEvent.HATCH_OPENED, current, detail=f"{evidence}, {why}")
            self._fx.alert(
                f"the tray of order {current.id} left the robot at room {current.room} {why}: the order"
                " is held; check the tray, then confirm it loaded again or cancel the order",
                current,
            )
            self._keypad = None
            self._fire(Trigger.TRAY_LOST)
            return
        self._fx.audit(AuditEvent.HATCH_OPENED, current, detail=evidence)
        self._fx.audit(AuditEvent.TRAY_REMOVED, current, detail=evidence)
        done = replace(current, status=OrderStatus.DELIVERED, code=None, ended_by=SYSTEM.name)
        self._fx.put(done)
        self._fx.audit(AuditEvent.DELIVERED, current)
        self._fx.message("delivery_confirmed", {"order": done.summary()}, room=current.room)
        self._current = None
        self._keypad = None
        self._fire(Trigger.TRAY_TAKEN)

    def tray(self, present: bool, now: float) -> Outcome:
        """The payload button's reading; a tray that vanishes while it should be aboard alerts staff.

        The first reading after a restart settles what the store says (`restore`). At the door
        after the right code, the tray leaving is the delivery itself, the hatch open (event 2 may
        have been lost on the wire; the base opens its hatch only on OPEN_SERVO after UNLOCK).
        """
        before, self._tray = self._tray, present
        if self._resuming is not None:
            return self._reconcile(present, now)
        current = self._current
        opened = self._state is _S.WAITING_DELIVERY and current is not None and current.opened_by is not None
        if not present and before is True and opened:
            self._fx = self._effects(now)
            self._tray_left("the tray left the button after OPEN_SERVO", aboard=True)
            return self._finish()
        if present or before is False or not self._tray_expected():
            return NOTHING
        self._fx = self._effects(now)
        order_id = self._current.id if self._current else self._returning_tray
        text = f"the tray of order {order_id} vanished during {self._state}: check the robot"
        self._fx.alert(text, self._current)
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
            self._fx = self._effects(now)
            self._fire(Trigger.BATTERY_LOW)
        elif self._state is _S.NEEDS_CHARGE and pct >= config.battery_charged_pct:
            self._fx = self._effects(now)
            self._fire(Trigger.BATTERY_CHARGED)
        elif self._state in (_S.GOING_TO_KITCHEN, _S.GOING_TO_ROOM) and pct < config.battery_critical_pct:
            self._fx = self._effects(now)
            reason = f"battery {pct} % fell below the critical {config.battery_critical_pct} %"
            self._end_current(OrderStatus.FAILED, SYSTEM, reason, Trigger.BATTERY_CRITICAL)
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
        self._fx = self._effects(now)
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
        self._fx.command(Action.UNLOCK, int(current.code or 0))
        if current.opened_by is not None:
            self._fx.command(Action.OPEN_SERVO)

    # ------------------------------------------------------------------ transitions

    def _fire(self, trigger: Trigger) -> None:
        """Apply the table's row for `trigger` in the current state: the one place the state changes."""
        row = transition(self._state, trigger)
        self._fx.state_changed |= row.to is not self._state
        self._state = row.to
        for effect in row.effects:
            self._apply(effect)

    def _apply(self, effect: Effect) -> None:
        fx, current = self._fx, self._current
        if effect in LCD_OF:
            fx.command(Action.LCD_MSG, LCD_OF[effect])
        elif effect is Effect.UNLOCK_CODE:
            fx.command(Action.UNLOCK, int(current.code or 0) if current else 0)
        elif effect is Effect.OPEN_SERVO:
            fx.command(Action.OPEN_SERVO)
        elif effect is Effect.CLOSE_SERVO:
            fx.command(Action.CLOSE_SERVO)
        elif effect is Effect.KEYPAD:
            assert current is not None
            self._keypad = self._new_keypad(current)
            self._reassert_at = fx.now + self._config.reassert_s
        elif effect is Effect.START_LEG:
            self._leg_since = fx.now
        elif effect is Effect.START_NEXT and self._queue:
            self._start(self._queue.popleft())

    def _start(self, order: Order) -> None:
        self._current = self._fx.put(replace(order, status=OrderStatus.ACTIVE))
        self._fx.audit(AuditEvent.STARTED, order)
        self._fire(Trigger.ORDER_STARTS)

    def _home(self) -> None:
        """Home is reached: a returned tray is unloaded, then idle (the next order starts) or charging."""
        if self._returning_tray is not None:
            self._fx.command(Action.UNLOCK, 0)  # the base opens its hatch only in delivery mode
            self._fx.command(Action.OPEN_SERVO)
            self._fx.audit(AuditEvent.TRAY_RETURNED, None, detail=f"order {self._returning_tray}")
            self._fx.alert(
                f"the tray of cancelled order {self._returning_tray} is back home, hatch open: take it out"
            )
            self._returning_tray = None
        low = self._battery is not None and self._battery < self._config.battery_low_pct
        self._fire(Trigger.HOME_REACHED_BATTERY_LOW if low else Trigger.HOME_REACHED)

    def _end_current(self, status: OrderStatus, actor: Actor, reason: str, trigger: Trigger) -> None:
        """Cancel or fail the current order; a loaded tray stays locked and goes home."""
        current = self._current
        assert current is not None
        self._fx.put(replace(current, status=status, code=None, ended_by=actor.name, reason=reason))
        event = AuditEvent.CANCELLED if status is OrderStatus.CANCELLED else AuditEvent.FAILED
        self._fx.audit(event, current, actor, detail=reason)
        tray_aboard = current.status is OrderStatus.LOADED and self._state is not _S.HELD
        self._current = None
        self._keypad = None
        if tray_aboard:
            self._returning_tray = current.id
        tray_note = ": its tray stays locked aboard; unload it at the kitchen" if tray_aboard else ""
        self._fx.alert(f"order {current.id} for room {current.room} {status}: {reason}{tray_note}", current)
        at_home = self._state is _S.WAITING_LOADING and self._config.kitchen_is_home
        self._fire(trigger)
        if at_home:
            self._home()

    def _leg_timed_out(self) -> None:
        timeout = self._config.leg_timeout_s
        if self._state is _S.RETURNING_HOME:
            self._fx.alert(
                f"home (marker {self.destination}) not reached within {timeout:.0f} s: still trying"
            )
            self._fire(Trigger.LEG_TIMEOUT)
            return
        target = "the kitchen" if self._state is _S.GOING_TO_KITCHEN else f"room {self._current.room}"
        reason = f"timeout: {target} (marker {self.destination}) not reached in {timeout:.0f} s"
        self._end_current(OrderStatus.FAILED, SYSTEM, reason, Trigger.LEG_TIMEOUT)

    def _unlock_keypad(self, actor: Actor, detail: str) -> None:
        assert self._keypad is not None
        self._keypad.unlock()
        self._fx.audit(AuditEvent.KEYPAD_UNLOCKED, self._current, actor, detail=detail)
        self._fx.command(Action.LCD_MSG, LcdMessage.ENTER_CODE)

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

    def _effects(self, now: float) -> Effects:
        return Effects(now, self._ids)

    def _finish(self) -> Outcome:
        row = self.saved().mission_row()
        changed = row if row != self._last_row else None
        self._last_row = row
        return self._fx.outcome(self._state, self._current, changed, self._robot_status())

    def _robot_status(self) -> dict[str, Any]:
        current = self._current
        return {
            "state": str(self._state),
            "order_id": current.id if current else None,
            "room": current.room if current else None,
            "destination": self.destination,
            "queue": [order.id for order in self._queue],
        }
