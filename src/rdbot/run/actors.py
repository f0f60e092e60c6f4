"""Scripted ward people for the simulation: staff order, load trays and charge the robot; patients type codes.

They act through the same doors as real people: requests to the brain (as a dashboard would
send them) and hands on the simulated robot (putting a tray on, taking it out, plugging the
charger in at the dock). They see only what their dashboard shows them: the messages visible to
their role and room. Every delay is drawn from the scenario's seeded generator, so a run is
reproducible.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rdbot.geometry import Pose
from rdbot.vocab import Actor, Message, Request, Role

if TYPE_CHECKING:
    from rdbot.sim.world import World

Submit = Callable[[Request], None]


@dataclass(frozen=True, slots=True)
class Delays:
    """Human reaction times, seconds (uniform between the two figures)."""

    load_tray: tuple[float, float] = (8.0, 25.0)
    confirm_loaded: tuple[float, float] = (1.0, 4.0)
    start_typing: tuple[float, float] = (3.0, 15.0)
    between_keys: tuple[float, float] = (0.3, 0.9)
    take_tray: tuple[float, float] = (2.0, 6.0)
    between_orders: tuple[float, float] = (0.5, 3.0)
    plug_in: tuple[float, float] = (10.0, 40.0)  # from "needs charging" to the charger plugged in


class Agenda:
    """Things to do at given times, done in time order (ties in the order they were planned)."""

    def __init__(self) -> None:
        self._items: list[tuple[float, int, Callable[[], None]]] = []
        self._seq = itertools.count()

    def at(self, when: float, action: Callable[[], None]) -> None:
        """Do `action` once the clock reaches `when`."""
        heapq.heappush(self._items, (when, next(self._seq), action))

    def run_due(self, now: float) -> None:
        """Do everything planned up to `now`."""
        while self._items and self._items[0][0] <= now:
            heapq.heappop(self._items)[2]()

    def __len__(self) -> int:
        return len(self._items)

    @property
    def next_s(self) -> float:
        """When the next thing planned is due (inf if nothing is)."""
        return self._items[0][0] if self._items else math.inf


class People:
    """The ward: one nurse placing `orders` and loading trays, and the patients of those rooms."""

    def __init__(
        self,
        world: World,
        submit: Submit,
        rng: np.random.Generator,
        orders: Sequence[str],
        *,
        start_s: float = 1.0,
        delays: Delays | None = None,
        nurse: str = "infirmier",
    ) -> None:
        self._world = world
        self._submit = submit
        self._rng = rng
        self._delays = delays or Delays()
        self.nurse = Actor(Role.STAFF, nurse)
        self.agenda = Agenda()
        self._codes: dict[str, str] = {}  # order id -> code, as each patient's dashboard shows it
        self._rooms: dict[str, str] = {}  # order id -> room
        self._loading = False
        self._typing: str | None = None  # the order whose code is being typed
        self._taking = False
        self._plugging = False
        self.log: list[tuple[float, str]] = []
        when = start_s
        for number, room in enumerate(orders, start=1):
            order_id = f"order-{number:03d}"
            self.agenda.at(when, self._order(order_id, room))
            when += self._draw(self._delays.between_orders)

    def _draw(self, bounds: tuple[float, float]) -> float:
        return float(self._rng.uniform(*bounds))

    def _order(self, order_id: str, room: str) -> Callable[[], None]:
        def place() -> None:
            self._rooms[order_id] = room
            fields = {"order": {"id": order_id, "room": room}}
            self._submit(Request("new_order", self.nurse, fields))

        return place

    # -- what the people see -------------------------------------------------------------------------

    def hear(self, message: Message, now: float) -> None:
        """A message reached the dashboards; each person reacts to what their own dashboard shows."""
        if message.action == "order_code":
            data = message.data
            patient = Actor(Role.PATIENT, f"patient {data['room']}", room=str(data["room"]))
            if message.visible_to(patient):
                self._codes[str(data["id"])] = str(data["code"])
        elif message.action == "robot_status":
            self._on_state(str(message.data.get("state")), message.data.get("order_id"), now)

    def _on_state(self, state: str, order_id: object, now: float) -> None:
        if state != "NEEDS_CHARGE" and self._world.plugged_in:
            self._world.unplug()  # charged: the nurse pulls the plug before the robot sets off
            self.log.append((now, "charger unplugged"))
        if state == "NEEDS_CHARGE" and not (self._plugging or self._world.plugged_in):
            self._plugging = True
            self.agenda.at(now + self._draw(self._delays.plug_in), self._plug_in)
        elif state == "WAITING_LOADING" and not self._loading:
            self._loading = True
            self.agenda.at(now + self._draw(self._delays.load_tray), self._load)
        elif state == "WAITING_DELIVERY" and isinstance(order_id, str) and self._typing != order_id:
            self._typing = order_id
            self.agenda.at(now + self._draw(self._delays.start_typing), self._type(order_id, now))

    def watch(self, now: float) -> None:
        """Look at the robot (each step): a patient takes the tray once the hatch opens."""
        if self._world.hatch_open and self._world.button and not self._taking:
            self._taking = True
            self.agenda.at(now + self._draw(self._delays.take_tray), self._take)
        self.agenda.run_due(now)

    # -- what the people do --------------------------------------------------------------------------

    def _load(self) -> None:
        if not self._world.button:
            self._world.load_tray()
        self.log.append((self._world.now, "tray loaded"))
        self.agenda.at(self._world.now + self._draw(self._delays.confirm_loaded), self._confirm)

    def _plug_in(self) -> None:
        self._plugging = False  # if the robot is not at its dock, the next status tries again
        if self._world.at_dock and not self._world.plugged_in:
            self._world.plug_in()
            self.log.append((self._world.now, "charger plugged in"))

    def _confirm(self) -> None:
        self._loading = False
        self._submit(Request("kitchen_loaded", self.nurse))

    def _type(self, order_id: str, now: float) -> Callable[[], None]:
        def start() -> None:
            room = self._rooms.get(order_id, "")
            patient = Actor(Role.PATIENT, f"patient {room}", room=room)
            when = self._world.now
            for key in [*self._codes.get(order_id, ""), "*"]:
                when += self._draw(self._delays.between_keys)
                self.agenda.at(when, self._press(patient, key))

        return start

    def _press(self, patient: Actor, key: str) -> Callable[[], None]:
        return lambda: self._submit(Request("keypad", patient, {"key": key}))

    def _take(self) -> None:
        self._taking = False
        if self._world.take_tray():
            self.log.append((self._world.now, "tray taken"))


class WardHands:
    """The people around a virtual base: trays go on at the kitchen and come out at the room; the charger.

    A tray is put on when the robot has stood still near the kitchen's pose for `load_after_s`
    with none aboard; it is taken `take_after_s` after the hatch opens. The virtual base cannot
    see the brain's state, so the charger is plugged in when the robot has stood still at its dock
    for `plug_after_s` with the battery below `plug_below_pct`, and pulled out when it moves.
    """

    def __init__(self, world: World, kitchen: Pose, *, load_after_s: float = 3.0, take_after_s: float = 2.0,
                 plug_after_s: float = 10.0, plug_below_pct: int = 25):
        self._world = world
        self._kitchen = kitchen
        self._load_after_s = load_after_s
        self._take_after_s = take_after_s
        self._plug_after_s = plug_after_s
        self._plug_below_pct = plug_below_pct
        self._still_since: float | None = None
        self._docked_since: float | None = None
        self._open_since: float | None = None

    def step(self) -> None:
        """Look at the robot and act when it is time."""
        world, now = self._world, self._world.now
        truth = world.truth
        near = math.hypot(truth.x - self._kitchen.x, truth.y - self._kitchen.y) < 1.0
        still = max(abs(v) for v in world.wheel_speeds) < 0.01
        if near and still and not world.button:
            self._still_since = now if self._still_since is None else self._still_since
            if now - self._still_since >= self._load_after_s:
                world.load_tray()
        else:
            self._still_since = None
        self._charger(now, still)
        if world.hatch_open and world.button:
            self._open_since = now if self._open_since is None else self._open_since
            if now - self._open_since >= self._take_after_s:
                world.take_tray()
        else:
            self._open_since = None

    def _charger(self, now: float, still: bool) -> None:
        world = self._world
        if not still:
            self._docked_since = None
            if world.plugged_in:
                world.unplug()
            return
        if world.plugged_in or not world.at_dock or world.battery_pct >= self._plug_below_pct:
            self._docked_since = None
            return
        self._docked_since = now if self._docked_since is None else self._docked_since
        if now - self._docked_since >= self._plug_after_s:
            world.plug_in()
