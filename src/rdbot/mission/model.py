"""Mission values: the states (SPEC §4's and HELD), order statuses, the order row, audit events, restarts."""

from __future__ import annotations

import enum
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any


class MissionState(enum.StrEnum):
    """The robot's mission state (SPEC §4)."""

    MISSION_IDLE = "MISSION_IDLE"
    GOING_TO_KITCHEN = "GOING_TO_KITCHEN"
    WAITING_LOADING = "WAITING_LOADING"
    GOING_TO_ROOM = "GOING_TO_ROOM"
    WAITING_DELIVERY = "WAITING_DELIVERY"
    RETURNING_HOME = "RETURNING_HOME"
    NEEDS_CHARGE = "NEEDS_CHARGE"
    HELD = "HELD"  # R.D's addition: a loaded order's tray is unaccounted for; staff reload or cancel


MOVING_STATES = frozenset(
    {MissionState.GOING_TO_KITCHEN, MissionState.GOING_TO_ROOM, MissionState.RETURNING_HOME}
)


class OrderStatus(enum.StrEnum):
    """Where an order is in its life: queued → active → loaded → delivered, or cancelled / failed."""

    QUEUED = "queued"  # waiting in the FIFO queue
    ACTIVE = "active"  # the robot is fetching it: going to the kitchen or waiting to be loaded
    LOADED = "loaded"  # the tray is aboard, hatch locked: going to the room or waiting for the code
    DELIVERED = "delivered"  # the hatch was opened and the tray taken
    CANCELLED = "cancelled"  # by staff
    FAILED = "failed"  # by the robot: leg timeout or critical battery

    @property
    def is_open(self) -> bool:
        """Whether the order can still change (queued, active or loaded)."""
        return self in _OPEN


_OPEN = frozenset({OrderStatus.QUEUED, OrderStatus.ACTIVE, OrderStatus.LOADED})


class AuditEvent(enum.StrEnum):
    """What the chain-of-custody trail records (never a code itself)."""

    CREATED = "created"
    QUEUED = "queued"
    STARTED = "started"
    ARRIVED = "arrived"
    LOADED = "loaded"
    CODE_ATTEMPT = "code_attempt"
    HATCH_OPENED = "hatch_opened"
    TRAY_REMOVED = "tray_removed"
    DELIVERED = "delivered"
    CANCELLED = "cancelled"
    FAILED = "failed"
    TRAY_RETURNED = "tray_returned"
    ALERT = "alert"
    KEYPAD_LOCKED = "keypad_locked"
    KEYPAD_UNLOCKED = "keypad_unlocked"
    RESUMED = "resumed"


@dataclass(frozen=True, slots=True)
class Order:
    """One delivery, as persisted: the store upserts this whole row by `id` on every change.

    `code` is the 6-digit delivery code while the order is open and None once it is closed: the
    store keeps no code of a finished delivery. Times are wall-clock and added by the store.
    """

    id: str
    room: str
    status: OrderStatus
    created_by: str
    code: str | None = None
    loaded_by: str | None = None
    opened_by: str | None = None  # who typed the right code (the hatch is unlocked from then on)
    ended_by: str | None = None  # who cancelled it, or "robot" for a delivery or failure
    reason: str | None = None  # why it was cancelled or failed

    def summary(self) -> dict[str, Any]:
        """The order as dashboards see it: every field except the code."""
        return {
            "id": self.id,
            "room": self.room,
            "status": str(self.status),
            "created_by": self.created_by,
            "loaded_by": self.loaded_by,
            "opened_by": self.opened_by,
            "ended_by": self.ended_by,
            "reason": self.reason,
        }

    def as_row(self) -> dict[str, Any]:
        """The full row, code included: the data of an "order" record."""
        return {**self.summary(), "code": self.code}

    @classmethod
    def from_row(cls, row: Mapping[str, Any]) -> Order:
        """Rebuild an order from `as_row()` output (or a store row with the same keys)."""
        names = {f.name for f in fields(cls)}
        missing = {"id", "room", "status", "created_by"} - row.keys()
        if missing:
            raise ValueError(f"an order row needs {sorted(missing)}; got keys {sorted(row)}")
        try:
            status = OrderStatus(row["status"])
        except ValueError:
            raise ValueError(
                f"order {row['id']!r}: status must be one of {[s.value for s in OrderStatus]},"
                f" got {row['status']!r}"
            ) from None
        return cls(**{**{k: v for k, v in row.items() if k in names}, "status": status})


@dataclass(frozen=True, slots=True)
class SavedMission:
    """What a restarted brain resumes from: the machine's state, its current order and the queue.

    Built by the store from its "mission" row and its open orders; taken by `MissionMachine.restore`.
    """

    state: MissionState = MissionState.MISSION_IDLE
    current: Order | None = None
    queue: tuple[Order, ...] = ()
    known_ids: frozenset[str] = frozenset()
    keypad_failures: int = 0
    keypad_locked: bool = False
    returning_tray: str | None = None  # id of a cancelled order whose tray is still aboard

    def mission_row(self) -> dict[str, Any]:
        """The data of a "mission" record: this value with orders named by id."""
        return {
            "state": str(self.state),
            "order_id": self.current.id if self.current else None,
            "keypad_failures": self.keypad_failures,
            "keypad_locked": self.keypad_locked,
            "returning_tray": self.returning_tray,
        }

    @classmethod
    def from_rows(cls, mission: Mapping[str, Any] | None, orders: Iterable[Order]) -> SavedMission:
        """Rebuild from a "mission" row (None: a fresh store) and every stored order, oldest first."""
        orders = tuple(orders)
        by_id = {o.id: o for o in orders}
        queue = tuple(o for o in orders if o.status is OrderStatus.QUEUED)
        if mission is None:
            mission = {"state": str(MissionState.MISSION_IDLE), "order_id": None}
        try:
            state = MissionState(mission["state"])
        except (KeyError, ValueError):
            raise ValueError(
                f"the saved mission state must be one of {[s.value for s in MissionState]},"
                f" got {mission.get('state')!r}"
            ) from None
        order_id = mission.get("order_id")
        current = by_id.get(order_id) if order_id is not None else None
        if order_id is not None and current is None:
            raise ValueError(f"the saved mission names order {order_id!r}, which the store does not hold")
        in_flight = [o.id for o in orders if o.status in (OrderStatus.ACTIVE, OrderStatus.LOADED)]
        expected = [current.id] if current is not None else []
        if in_flight != expected:
            raise ValueError(
                f"the saved mission (state {state}, order {order_id!r}) disagrees with the orders"
                f" in flight {in_flight}: the store was written outside `Store.apply`"
            )
        return cls(
            state=state,
            current=current,
            queue=queue,
            known_ids=frozenset(by_id),
            keypad_failures=int(mission.get("keypad_failures", 0)),
            keypad_locked=bool(mission.get("keypad_locked", False)),
            returning_tray=mission.get("returning_tray"),
        )

    def check(self, rooms: Mapping[str, tuple[int, ...]]) -> None:
        """ValueError if this contradicts itself (state vs. its order) or names a room `rooms` lacks."""
        expected = _ORDER_STATES.get(self.state)
        current = self.current
        if expected is None and current is not None:
            raise ValueError(f"a saved {self.state} mission has no current order, got order {current.id!r}")
        if expected is not None and (current is None or current.status is not expected):
            found = f"order {current.id!r} {current.status}" if current else "no order"
            raise ValueError(f"a saved {self.state} mission needs its order {expected}, got {found}")
        for order in (*self.queue, *([current] if current else [])):
            if order.room not in rooms:
                raise ValueError(
                    f"saved order {order.id!r} is for room {order.room!r}, which this site does not have:"
                    " restore the site's room or cancel the order in the store"
                )


_ORDER_STATES = {
    MissionState.GOING_TO_KITCHEN: OrderStatus.ACTIVE,
    MissionState.WAITING_LOADING: OrderStatus.ACTIVE,
    MissionState.GOING_TO_ROOM: OrderStatus.LOADED,
    MissionState.WAITING_DELIVERY: OrderStatus.LOADED,
    MissionState.HELD: OrderStatus.LOADED,
}


def site_rooms_checked(site_rooms: Mapping[str, int | Sequence[int]]) -> dict[str, tuple[int, ...]]:
    """Room name → its marker ids (the first is driven to); ValueError naming a bad room or marker."""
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
