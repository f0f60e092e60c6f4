"""A brain tick's effects: the commands, messages, records and errors it produces, and its words to staff.

`Effects` collects them while the tick runs (the mission's `Outcome`s, the pilot's commands, the
brain's own alerts, notes and refusals) and `Effects.output` freezes them into the `BrainOutput`
the shell carries out: persist `records` first, then send `command` and `messages`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rdbot.geometry import Pose
from rdbot.mission import AuditEvent, Outcome
from rdbot.protocol import Command, Form
from rdbot.vocab import SYSTEM, Actor, Message, Record, Role

_ALERT = str(AuditEvent.ALERT)
_SYSTEM_ROLE = str(SYSTEM.role)


@dataclass(frozen=True, slots=True)
class BrainOutput:
    """One tick's effects: persist `records` first, then send `command` and `messages`."""

    command: bytes  # zero or more commands, in order, in the site's wire form
    messages: tuple[Message, ...] = ()
    records: tuple[Record, ...] = ()
    errors: tuple[str, ...] = ()


NO_EFFECTS = BrainOutput(b"")


class Effects:
    """What the tick being handled has produced so far."""

    __slots__ = ("commands", "messages", "records", "errors")

    def __init__(self) -> None:
        self.commands: list[Command] = []
        self.messages: list[Message] = []
        self.records: list[Record] = []
        self.errors: list[str] = []

    def add(self, outcome: Outcome) -> None:
        """Take in a mission outcome."""
        if outcome.messages:
            self.messages += outcome.messages
        if outcome.records:
            self.records += outcome.records
        if outcome.base_commands:
            self.commands += outcome.base_commands
        if outcome.error:
            self.errors.append(outcome.error)

    def alert(self, text: str, kind: str, order_id: str | None, audit_id: str, now: float) -> None:
        """Tell staff at once and keep it in the audit trail (as `audit_id`, at `now`)."""
        data = {"msg": text, "kind": kind, "order_id": order_id}
        self.messages.append(Message("alert", data, staff_only=True))
        audit = {
            "id": audit_id, "event": _ALERT, "order_id": order_id, "actor": SYSTEM.name,
            "role": _SYSTEM_ROLE, "detail": text,
        }
        self.records.append(Record("audit", audit, now))

    def tell(self, kind: str, text: str, pose: Pose) -> None:
        """A navigation note for staff, with where the robot is."""
        data = {"kind": kind, "msg": text, "x": pose.x, "y": pose.y, "angle": math.degrees(pose.theta)}
        self.messages.append(Message("nav_event", data, staff_only=True))

    def refuse(self, text: str, actor: Actor | None) -> None:
        """An input refused: the error, and a message to whoever sent it (staff when unknown)."""
        self.errors.append(text)
        room = actor.room if actor is not None and actor.role is Role.PATIENT else None
        self.messages.append(Message("error", {"msg": text}, room=room, staff_only=room is None))

    def output(self, form: Form) -> BrainOutput:
        """The tick's effects, frozen; the commands in `form`'s wire bytes."""
        commands = self.commands
        if not commands:
            if not (self.messages or self.records or self.errors):
                return NO_EFFECTS  # most ticks between navigation steps
            command = b""
        elif len(commands) == 1:
            command = commands[0].to_bytes(form)
        else:
            command = b"".join(c.to_bytes(form) for c in commands)
        return BrainOutput(command, tuple(self.messages), tuple(self.records), tuple(self.errors))
