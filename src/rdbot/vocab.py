"""The system's shared words: who asks (Actor, Role), what (Request), what comes out (Message, Record).

The bottom of the house (docs/architecture.md): mission, brain, store, web and run all speak
these, and this module imports nothing of rdbot. The one validator of each shared field lives
here too (order ids, room names, roles, keypad keys); each raises `VocabError`, a ValueError
whose one-line message names the field, what was expected and what came.
"""

from __future__ import annotations

import enum
import re
from collections.abc import Collection, Mapping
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


class RequestKind(enum.StrEnum):
    """What a staff member or a patient may ask of the robot (SPEC §5 names)."""

    NEW_ORDER = "new_order"
    KITCHEN_LOADED = "kitchen_loaded"
    ORDER_CANCELLED = "order_cancelled"
    KEYPAD = "keypad"
    UNLOCK_KEYPAD = "unlock_keypad"


STAFF_ROLES = frozenset({Role.STAFF, Role.SYSTEM})
ROLES_FOR: Mapping[RequestKind, frozenset[Role]] = {
    RequestKind.NEW_ORDER: STAFF_ROLES,
    RequestKind.KITCHEN_LOADED: STAFF_ROLES,
    RequestKind.ORDER_CANCELLED: STAFF_ROLES,
    RequestKind.UNLOCK_KEYPAD: STAFF_ROLES,
    RequestKind.KEYPAD: frozenset(Role),  # a patient of another room is refused by the mission
}


@dataclass(frozen=True, slots=True)
class Request:
    """A staff or patient action, named like the WebSocket messages of SPEC §5.

    Actions (`RequestKind`; a known name given as text becomes the enum): "new_order" (fields:
    order {id, room}), "kitchen_loaded", "order_cancelled" (id), "keypad" (key: one of 0-9 A-D *
    #), "unlock_keypad" (staff). An unknown action stays text, for the mission to refuse by name.
    """

    action: RequestKind | str
    actor: Actor
    fields: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.action, str) and self.action in RequestKind._value2member_map_:
            object.__setattr__(self, "action", RequestKind(self.action))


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


class RecordKind(enum.StrEnum):
    """What a `Record` holds (see `Record`)."""

    ORDER = "order"
    AUDIT = "audit"
    MISSION = "mission"
    POSE = "pose"


@dataclass(frozen=True, slots=True)
class Record:
    """Something to persist before the messages that follow it are delivered.

    kind: "order" (data: the whole order row, upserted by id), "audit" (data: id, event, order_id,
    actor, role, detail), "mission" (data: the mission's resumable state, replaced) or "pose" (data:
    x, y, theta, position_m, heading: the localisation estimate, replaced). `at` is the
    brain's time of the event (seconds, the clock the shell passes in); the store adds the
    wall-clock timestamp.
    """

    kind: RecordKind | str
    data: Mapping[str, Any]
    at: float


# ---------------------------------------------------------------------- one validator per field

ORDER_ID_CHARS = "1-40 letters, digits, '.', '_' or '-'"
ORDER_ID_PATTERN = "[A-Za-z0-9._-]{1,40}"
"""What an order id may be (the API's schema states it too)."""
_ORDER_ID_RE = re.compile(ORDER_ID_PATTERN)
MAX_ECHO = 64  # the most characters of a client's input an error message quotes
KEYS = frozenset("0123456789ABCD*#")


class VocabError(ValueError):
    """A field that breaks its rule; the message names the field, the rule and what came."""


def order_id(raw: object, what: str) -> str:
    """`raw` as an order id (1-40 letters, digits, '.', '_' or '-'; integers are taken as text)."""
    if isinstance(raw, int) and not isinstance(raw, bool):
        raw = str(raw)
    if not isinstance(raw, str) or not _ORDER_ID_RE.fullmatch(raw):
        raise VocabError(f"{what}: `id` must be {ORDER_ID_CHARS}, got {quoted(raw)}")
    return raw


def room_name(raw: object, rooms: Collection[str], what: str) -> str:
    """`raw` as one of the site's `rooms`, exactly as the site spells it."""
    if not isinstance(raw, str) or raw not in rooms:
        names = sorted(rooms)
        shown = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
        raise VocabError(f"{what}: unknown room {quoted(raw)}; this site's rooms are {shown}")
    return raw


def role_may(role: Role, kind: RequestKind) -> None:
    """Nothing when `role` may ask for `kind`; VocabError saying who may otherwise."""
    if role not in ROLES_FOR[kind]:
        raise VocabError(
            f"{kind} refused: not allowed for a {role}: only staff may do this; a patient may use the keypad"
        )


def keypad_key(raw: object) -> str:
    """One keypad key as a one-character string (A-D upper case); digits may come as integers 0-9."""
    if isinstance(raw, int) and not isinstance(raw, bool) and 0 <= raw <= 9:
        return str(raw)
    if isinstance(raw, str) and len(raw) == 1 and raw.upper() in KEYS:
        return raw.upper()
    raise VocabError(f"keypad: field 'key' must be one of 0-9, A-D, * or #, got {quoted(raw)}")


def quoted(value: object, *, bare: bool = False) -> str:
    """`value` as an error message shows it: its repr (or `str` when `bare`), cut to `MAX_ECHO` characters.

    A cut value ends with "…" and says how long it was, so a 5 MB id gets a one-line answer.
    """
    text = str(value) if bare else repr(value)
    if len(text) <= MAX_ECHO:
        return text
    return f"{text[:MAX_ECHO]}… ({len(text)} characters)"
