"""Resuming after a restart: the store's mission comes back, and is checked against the base before acting."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

from rdbot.mission.effects import Effects
from rdbot.mission.keypad import Keypad
from rdbot.mission.model import MOVING_STATES, AuditEvent, MissionState, Order, SavedMission
from rdbot.mission.outcome import Outcome
from rdbot.mission.table import Effect, Trigger
from rdbot.protocol import Action, LcdMessage

_S = MissionState
_TRAY_ABOARD = frozenset({_S.GOING_TO_ROOM, _S.WAITING_DELIVERY})  # where the store says a tray is aboard


class Restart:
    """The restart half of `MissionMachine` (docs/missions.md, "Restart")."""

    _rooms: dict[str, tuple[int, ...]]
    _state: MissionState
    _current: Order | None
    _queue: deque[Order]
    _known: set[str]
    _keypad: Keypad | None
    _returning_tray: str | None
    _leg_since: float | None
    _resuming: SavedMission | None
    _last_row: dict[str, Any]
    _fx: Effects
    destination: int | None
    _effects: Callable[[float], Effects]
    _finish: Callable[[], Outcome]
    _fire: Callable[[Trigger], None]
    _apply: Callable[[Effect], None]
    _door_command: Callable[[], None]
    _new_keypad: Callable[..., Keypad]

    def restore(self, saved: SavedMission, now: float) -> Outcome:
        """Resume after a restart (docs/missions.md, "Restart"); only on a machine that has done nothing.

        A mission whose order the store calls loaded sends nothing and drives nowhere until the
        base's first tray reading (`tray`): with the tray aboard it resumes, without it the order
        is held (HELD) and staff are alerted "tray missing after restart".
        """
        if self._known or self._state is not _S.MISSION_IDLE:
            raise ValueError("restore() takes a fresh MissionMachine: this one has already handled orders")
        saved.check(self._rooms)
        self._fx = self._effects(now)
        self._state = saved.state  # not a transition: the saved state is loaded as it was
        self._current = saved.current
        self._queue = deque(saved.queue)
        self._known = set(saved.known_ids)
        self._returning_tray = saved.returning_tray
        self._last_row = saved.mission_row()
        self._fx.state_changed = True
        self._fx.audit(AuditEvent.RESUMED, saved.current, detail=f"restarted in {saved.state}")
        if saved.state in _TRAY_ABOARD:
            self._resuming = saved
        else:
            self._resume_effects(saved, now)
        return self._finish()

    def _reconcile(self, present: bool, now: float) -> Outcome:
        """The first tray reading after restoring a loaded order: resume, or hold it if the tray is gone."""
        saved, self._resuming = self._resuming, None
        assert saved is not None and self._current is not None
        self._fx = self._effects(now)
        self._fx.state_changed = True  # the destination is known again
        if present:
            self._resume_effects(saved, now)
        else:
            current = self._current
            self._fx.alert(
                f"tray missing after restart: order {current.id} for room {current.room} is held, not"
                " delivered; put its tray back and confirm it loaded, or cancel the order",
                current,
            )
            self._fire(Trigger.TRAY_MISSING)
        return self._finish()

    def _resume_effects(self, saved: SavedMission, now: float) -> None:
        current = saved.current
        if saved.state in MOVING_STATES:
            self._leg_since = now
            self._fx.alert(
                f"the brain restarted during {saved.state}: resuming toward marker {self.destination};"
                " the position is uncertain until the next marker",
                current,
            )
        elif saved.state is _S.WAITING_DELIVERY and current is not None:
            self._keypad = self._new_keypad(current, saved.keypad_failures)
            if saved.keypad_locked:
                self._keypad.lock(now)
            self._door_command()
            if current.opened_by is None:
                self._fx.command(Action.LCD_MSG, LcdMessage.ENTER_CODE)
        elif saved.state is _S.NEEDS_CHARGE:
            self._fx.command(Action.LCD_MSG, LcdMessage.BATTERY_LOW)
        else:
            self._apply(Effect.LCD_READY)
            if saved.state is _S.MISSION_IDLE:
                self._apply(Effect.START_NEXT)
