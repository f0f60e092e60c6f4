"""What crosses the brain's boundary: requests in, dashboard messages and store records out."""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


class Role(enum.StrEnum):
    """Who is asking: staff see and command everything, a patient only their own room."""

    STAFF = "staff"
    PATIENT = "patient"
    SYSTEM = "system"  # the robot itself, a scenario script, a restart


@dataclass(frozen=True, slots=True)
class Actor:
    """The authenticated person (or the system) behind a request; recorded in the audit trail."""

    role: Role
    name: str
    room: str | None = None  # a patient's room


SYSTEM = Actor(Role.SYSTEM, "robot")


@dataclass(frozen=True, slots=True)
class Request:
    """A staff or patient action, named like the WebSocket messages of SPEC §5.

    Actions: "new_order" (fields: order {id, room}), "kitchen_loaded", "order_cancelled" (id),
    "keypad" (key: one of 0-9 A-D * #), "unlock_keypad" (staff).
    """

    action: str
    actor: Actor
    fields: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Message:
    """A brain → dashboard message: `action` is a SPEC §5 name, `data` its JSON-able payload.

    Delivery: staff receive every message; a patient receives only messages whose `room` is their
    own and that are not `staff_only`. Messages with no room are for staff only unless `public`.
    """

    action: str
    data: Mapping[str, Any]
    room: str | None = None
    staff_only: bool = False
    public: bool = False

    def visible_to(self, actor: Actor) -> bool:
        """Whether this message may be sent to `actor`'s dashboard."""
        if actor.role is not Role.PATIENT:
            return True
        if self.staff_only:
            return False
        return self.public or (self.room is not None and self.room == actor.room)


@dataclass(frozen=True, slots=True)
class Record:
    """Something to persist before the messages that follow it are delivered.

    kind: "order" (data: the whole order row, upserted by id), "audit" (data: id, event, order_id,
    actor, role, detail), "mission" (data: the mission's resumable state, replaced) or "pose" (data:
    x, y, theta, position_m, heading: the localisation estimate, replaced). `at` is the
    brain's time of the event (seconds, the clock the shell passes in); the store adds the
    wall-clock timestamp.
    """

    kind: str
    data: Mapping[str, Any]
    at: float
