"""What one mission input produces so far, and how it becomes an `Outcome` (records, messages, commands)."""

from __future__ import annotations

from typing import Any

from rdbot.mission.model import AuditEvent, MissionState, Order
from rdbot.mission.outcome import Outcome
from rdbot.protocol import Action, Command
from rdbot.vocab import SYSTEM, Actor, Message, Record, Request, Role


class AuditIds:
    """Unique audit row ids, `<run>-<sequence>`: a replayed batch never doubles a row."""

    def __init__(self, run: str) -> None:
        self._run = run
        self._seq = 0

    def next(self) -> str:
        """The next id of this run."""
        self._seq += 1
        return f"{self._run}-{self._seq}"


class Effects:
    """The orders changed, audit rows, messages and base commands of the input being handled."""

    def __init__(self, now: float, ids: AuditIds) -> None:
        self.now = now
        self._ids = ids
        self.messages: list[Message] = []
        self.orders: dict[str, Order] = {}
        self.audit_rows: list[Record] = []
        self.commands: list[Command] = []
        self.state_changed = False

    def put(self, order: Order) -> Order:
        """An order changed: its whole row is persisted and its room told."""
        self.orders[order.id] = order
        return order

    def command(self, action: Action, arg: int = 0) -> None:
        """A command for the base, sent after the records are persisted."""
        self.commands.append(Command(action, arg))

    def message(self, action: str, data: dict[str, Any], room: str | None = None) -> None:
        """A message for the order's room (and staff)."""
        self.messages.append(Message(action, data, room=room))

    def audit(self, event: AuditEvent, order: Order | None, actor: Actor = SYSTEM, detail: str = "") -> None:
        """One chain-of-custody row."""
        data = {
            "id": self._ids.next(),
            "event": str(event),
            "order_id": order.id if order else None,
            "actor": actor.name,
            "role": str(actor.role),
            "detail": detail,
        }
        self.audit_rows.append(Record("audit", data, self.now))

    def alert(self, text: str, order: Order | None = None) -> None:
        """Staff are told `text`, and the audit trail keeps it."""
        self.audit(AuditEvent.ALERT, order, detail=text)
        data = {"msg": text, "order_id": order.id if order else None}
        self.messages.append(Message("alert", data, staff_only=True))

    def outcome(
        self,
        state: MissionState,
        current: Order | None,
        mission_row: dict[str, Any] | None,
        robot_status: dict[str, Any],
    ) -> Outcome:
        """Records (orders, audit, the mission row when it changed), then messages, then commands."""
        records = [Record("order", order.as_row(), self.now) for order in self.orders.values()]
        records += self.audit_rows
        if mission_row is not None:
            records.append(Record("mission", mission_row, self.now))
        messages = list(self.messages)
        updates = dict(self.orders)
        if self.state_changed and current is not None:
            updates.setdefault(current.id, current)
        for order in updates.values():
            robot = str(state) if current is not None and order.id == current.id else None
            messages.append(
                Message("status_update", {"order": order.summary(), "state": robot}, room=order.room)
            )
        if self.state_changed:
            messages.append(Message("robot_status", robot_status, staff_only=True))
        return Outcome(tuple(messages), tuple(records), tuple(self.commands))


def refusal(req: Request, reason: str, action: str) -> Outcome:
    """A refused request: one message to the requester (a patient's room, else staff), nothing else."""
    room = req.actor.room if req.actor.role is Role.PATIENT else None
    message = Message(action, {"request": req.action, "msg": reason}, room=room, staff_only=room is None)
    return Outcome(messages=(message,), error=reason)

