"""The lock-step simulation: world, base and brain on one virtual clock, bytes through the codec.

    sim = Simulation(demo_site(), tmp_path / "rdbot.sqlite", seed=1, people=6)
    sim.order("F-032")            # as the nurse's dashboard would
    sim.run_for(600.0)            # ten simulated minutes, as fast as the machine goes

Each step the base controller runs on the simulated hardware, the world advances, and the brain
ticks whenever bytes, detections or requests have arrived, and at least every `brain_period_s`.
Brain and base share nothing but the in-memory link, which models the line rate (and, on request,
its faults), so every byte crosses the real codec.

How far a step goes (`SimOptions.stepping`):
- "event": to the next moment anything happens - the base's next ramp step,
  telemetry packet, centering update or watchdog deadline (`BaseController.next_tick_s`), bytes
  arriving at either end of the line, the rangers' refresh, a camera frame, the people's next
  look round, the brain's period, the ward's next planned action, each met at the fixed step's
  first tick at or after it (the same float times, so both modes see the same noise at the same
  moments). Between two such moments the motor drivers' targets are constant, and the world
  integrates the body's motion exactly over the span and sweeps it for contact
  (`World.advance_to`). While the base calibrates or pivots toward a goal it wants a tick every
  `step_s`.
- "fixed" (the default): every `step_s` (5 ms by default), the reference event stepping is checked
  against. The world's physics is the same exact one (each step a span of `step_s`), and the event
  base integrates the span's gyro samples one by one (`World.gyro_samples`), so both give the same
  run; they cost about the same on the full stack, and fixed stays the default (docs/simulator.md,
  "Event stepping").
  The firmware base (`firmware`, simavr) always steps fixed: it runs its own clock cycles.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rdbot._lazy import lazy_module
from rdbot.base.controller import BaseConfig, BaseController
from rdbot.base.simavr import SimavrBase
from rdbot.brain.core import BrainCore
from rdbot.geometry import Pose
from rdbot.protocol import LinkFaults, memory_pair
from rdbot.run.actors import Agenda, Delays, People, WardHands
from rdbot.run.service import BrainService
from rdbot.run.simworld import SavedWorld
from rdbot.sim.scenery.obstacles import Box
from rdbot.sites import Site
from rdbot.store import Store
from rdbot.vocab import Actor, Message, Request, Role

if TYPE_CHECKING:
    from rdbot.sim.world import WorldParams

# The world and its compiled kernels (numba) load when the world is built: `rdbot sim` serves first.
sim_floor, sim_hardware, sim_world = (lazy_module(f"rdbot.sim.{n}") for n in ("floor", "hardware", "world"))

NURSE = Actor(Role.STAFF, "infirmier")
_WORLD_SAVE_S = 1.0  # simulated seconds between two saves of the world (`world_path`)
STEPPINGS = ("event", "fixed")
_ON_TICK_S = 1e-9  # what is due this soon after a tick of the fixed step's grid is met at that tick


@dataclass(frozen=True, slots=True)
class SimOptions:
    """Everything that shapes a simulated run besides the site."""

    seed: int = 0
    people: int = 0
    obstacles: tuple[Box, ...] = ()
    faults: LinkFaults | None = None
    orders: tuple[str, ...] = ()
    battery_pct: float | None = None
    step_s: float = 0.005
    brain_period_s: float = 0.05
    delays: Delays = field(default_factory=Delays)
    scripted: bool = True  # scripted nurse and patients; False: only hands for trays (people use the web)
    world: WorldParams | None = None
    firmware: Path | None = None  # an AVR ELF: the base is that firmware in simavr, not BaseController
    camera_frames: bool = False  # the camera renders frames read by rdbot.vision.detect (slow, real)
    stepping: str = "fixed"  # "event": from one event to the next; "fixed": every step_s (see the module)

    def __post_init__(self) -> None:
        if self.stepping not in STEPPINGS:
            raise ValueError(f"SimOptions.stepping must be one of {', '.join(STEPPINGS)}, "
                             f"got {self.stepping!r}")


class Simulation:
    """One simulated robot in one simulated hospital, run in virtual time."""

    def __init__(
        self,
        site: Site,
        store_path: str | Path,
        options: SimOptions | None = None,
        world_path: Path | None = None,
        *,
        build_world: bool = True,
    ) -> None:
        """`world_path`, when given, is where the world is saved once a simulated second; a world
        saved there before is restored (robot pose, tray, battery, people's seed) and the brain
        resumes from the store's pose rather than the kitchen's (`rdbot sim` after a restart).

        With `build_world=False` the world (its distance field, its compiled kernels) is built by
        `build_world()` or the first step, not here: `rdbot sim` serves its dashboard first."""
        self.site = site
        self.options = opts = options or SimOptions()
        self.now = 0.0
        home = site.markers[site.kitchen_marker].pose
        self._saved = saved = SavedWorld.load(world_path) if world_path is not None else None
        self.seed = saved.seed if saved is not None else opts.seed
        self._start = Pose(saved.x, saved.y, saved.theta) if saved is not None else home
        self._world_path = world_path
        self._next_world_save = 0.0
        self.base: BaseController | SimavrBase = (
            BaseController(BaseConfig.from_settings(site.base_settings)) if opts.firmware is None
            else SimavrBase(opts.firmware)
        )
        self.brain_link, self.base_link = memory_pair(lambda: self.now, faults=opts.faults, seed=opts.seed)
        self._store_path = store_path
        self.store = Store(store_path, durable=False)
        self.service = self._brain(start=None if saved is not None else home)
        self._pending: list[Request] = []
        self._next_brain = 0.0
        self.brain_restarts = 0
        self.messages: deque[tuple[float, Message]] = deque(maxlen=100_000)  # the newest, for tests
        self.people: People | None = None
        self._hands: Callable[[float], None] | None = None
        self._agenda: Agenda | None = None  # what the scripted people plan, for event stepping
        self.service.subscribe(self._hear)
        if build_world:
            self.build_world()

    def build_world(self) -> None:
        """Build the world, the people and the ward's hands, if not yet done (`build_world=False`)."""
        if self._hands is not None:
            return
        site, opts, saved = self.site, self.options, self._saved
        home = site.markers[site.kitchen_marker].pose
        params = opts.world or sim_world.WorldParams()
        battery_pct = saved.battery_pct if saved is not None else opts.battery_pct
        if battery_pct is not None:
            params = replace(params, battery=replace(params.battery, start_pct=battery_pct))
        if opts.camera_frames:
            camera = replace(params.camera, frames=True, marker_side_m=site.marker_side_m)
            params = replace(params, camera=camera)
        floor = sim_floor.Floor(site.walls(), site.meters_per_pixel, opts.obstacles)
        self.world = sim_world.World(
            floor, self._start, markers=site.markers.values(), params=params, seed=self.seed,
            people=opts.people, dock=home,
        )
        if saved is not None and saved.tray:
            self.world.load_tray()
        rng = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(2)[1])
        if opts.scripted:
            self.people = People(self.world, self._pending.append, rng, opts.orders, delays=opts.delays)
            self._hands = self.people.watch
            self._agenda = self.people.agenda
        else:
            hands = WardHands(self.world, home)
            self._hands = lambda _now: hands.step()

    def _brain(self, start: Pose | None) -> BrainService:
        store = self.store
        core = BrainCore(self.site, restored=store.restore(), start=start, last_pose=store.restore_pose())
        return BrainService(
            self.site, core, self.store, self.brain_link, lambda: self.now, simulation=True, extras=self.truth
        )

    def restart_brain(self) -> None:
        """Kill the brain mid-whatever and start a new one from the store, as the supervisor would.

        Nothing of the old brain survives but its store file: the new one starts from the pose the
        old one last saved (with its uncertainty grown) and resumes what the store holds.
        The base, the world and the wire go on untouched.
        """
        listeners, watchers = self.service.listeners, self.service.frame_watchers
        self.store.close()
        self.store = Store(self._store_path, durable=False)
        self.service = self._brain(start=None)
        for listener in listeners:
            self.service.subscribe(listener)
        for watcher in watchers:
            self.service.watch_frames(watcher)
        self.brain_restarts += 1

    def hang_brain(self, seconds: float) -> None:
        """The brain's loop hangs for `seconds`, then is killed and replaced (`restart_brain`).

        Meanwhile the base, the world and the wire go on: the base carries out its last command
        until its own watchdog stops it, and what it sends meanwhile is lost (the line drops what a
        stopped reader leaves unread), as are the camera's detections. Requests wait for the new
        brain, as a dashboard retries.
        """
        self.build_world()
        end = self.now + seconds
        while self.now < end:
            self._step_world()
            self.brain_link.read()
            self.world.take_detections()
        self.restart_brain()

    def _hear(self, message: Message) -> None:
        self.messages.append((self.now, message))
        if self.people is not None:
            self.people.hear(message, self.now)

    # -- running ---------------------------------------------------------------------------------

    def step(self) -> None:
        """Advance everything by one step (the first one builds the world if it was not)."""
        if self._hands is None:
            self.build_world()
        self._step_world()
        telemetry = self.brain_link.read()
        detections = self.world.take_detections()
        if telemetry or detections or self._pending or self.now >= self._next_brain:
            requests, self._pending[:] = tuple(self._pending), []
            self.service.tick(telemetry, detections, requests)
            self._next_brain = self.now + self.options.brain_period_s

    @property
    def events(self) -> bool:
        """Whether it steps from event to event: asked for, and the base is the Python controller (a test
        may put another in its place)."""
        return self.options.stepping == "event" and isinstance(self.base, BaseController)

    def _step_world(self) -> None:
        """The base, the world and the ward's hands, one step on; the world saved once a second."""
        if self.events:
            self._step_to_next_event()
        else:
            sim_hardware.step_base(self.base, self.world, self.base_link, self.options.step_s)
        self.now = self.world.now
        self._hands(self.now)  # type: ignore[misc]  # built by build_world() before any step
        if self._world_path is not None and self.now >= self._next_world_save:
            self._next_world_save = self.now + _WORLD_SAVE_S
            self.saved_world().save(self._world_path)

    def _step_to_next_event(self) -> None:
        """The base ticks now, then the world goes on, in one span, to the next moment anything happens."""
        base, world, link, now = self.base, self.world, self.base_link, self.now
        assert isinstance(base, BaseController)  # `events`
        outputs = base.tick(now, link.read(), world.readings(), world.gyro_samples)
        if outputs.tx:
            link.write(outputs.tx)
        agenda = self._agenda.next_s if self._agenda is not None else math.inf
        step = self.options.step_s
        until = now + sim_world.MAX_SPAN_S
        for due in (base.next_tick_s(step), world.next_event_s, link.next_arrival_s,
                    self.brain_link.next_arrival_s, self._next_brain, agenda):
            if now < due < until:  # what is due now or past (a hung brain's period) is met now
                until = due
        tick = now + step  # met at the fixed step's first tick at or after it, as the reference meets it:
        while tick < until - _ON_TICK_S:  # the same float sums of `step_s`
            tick += step
        world.advance_to(tick, outputs)

    def saved_world(self) -> SavedWorld:
        """What a restart restores of this world now."""
        truth, world = self.world.truth, self.world
        return SavedWorld(truth.x, truth.y, truth.theta, world.button, world.battery_level, self.seed)

    def run_for(self, seconds: float, *, until: Callable[[], bool] | None = None) -> bool:
        """Step for `seconds` of simulated time, or until `until()` holds; True if it did."""
        end = self.now + seconds
        while self.now < end:
            self.step()
            if until is not None and until():
                return True
        return False

    def order(self, room: str, order_id: str | None = None, actor: Actor = NURSE) -> None:
        """Ask for a delivery as a dashboard would (it reaches the brain at the next step)."""
        order_id = order_id or f"manual-{len(self.messages)}-{int(self.now * 1000)}"
        self._pending.append(Request("new_order", actor, {"order": {"id": order_id, "room": room}}))

    def request(self, request: Request) -> None:
        """Any other staff or patient action, delivered at the next step."""
        self._pending.append(request)

    # -- what a dashboard or a test wants to know ------------------------------------------------

    @property
    def state(self) -> str:
        """The brain's mission state name."""
        return str(self.service.core.snapshot()["state"])

    def truth(self) -> dict[str, Any]:
        """Ground truth for the dashboard: the true pose and the people (none before the world is built)."""
        built = self._hands is not None
        pose = self.world.truth if built else self._start
        return {
            "truth": {"x": pose.x, "y": pose.y, "angle": math.degrees(pose.theta)},
            "people": [{"x": p.x, "y": p.y} for p in self.world.people] if built else [],
        }

    def localisation_error(self) -> float:
        """Distance in metres between the brain's estimate and the true position."""
        snap = self.service.core.snapshot()
        truth = self.world.truth
        return math.hypot(snap["x"] - truth.x, snap["y"] - truth.y)

    def close(self) -> None:
        """Release the store, and the firmware's simulator if the base is one."""
        self.store.close()
        if isinstance(self.base, SimavrBase):
            self.base.close()


def scenario_trolleys(site: Site, count: int, seed: int) -> tuple[Box, ...]:
    """A scenario's `count` parked trolleys for `seed` (its third seeded stream), clear of the kitchen:
    the same for `rdbot scenario run` and a suite's run of that seed."""
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])
    return parked_trolleys(site, count, rng, (site.markers[site.kitchen_marker].pose,))


def parked_trolleys(
    site: Site, count: int, rng: np.random.Generator, avoid: Sequence[Pose] = ()
) -> tuple[Box, ...]:
    """`count` trolleys parked against corridor walls at seeded places, clear of `avoid` poses."""
    grid = site.grid()
    free = np.argwhere(~grid.blocked)
    boxes: list[Box] = []
    tries = 0
    while len(boxes) < count and tries < 1000 * max(count, 1):
        tries += 1
        row, col = free[rng.integers(len(free))]
        x, y = grid.center_of(int(row), int(col))
        box = _against_wall(site, x, y)
        if box is None or any(math.hypot(box.x - p.x, box.y - p.y) < 2.5 for p in avoid):
            continue
        if all(math.hypot(box.x - b.x, box.y - b.y) > 3.0 for b in boxes):
            boxes.append(box)
    return tuple(boxes)


def _against_wall(site: Site, x: float, y: float) -> Box | None:
    """A 1.0 x 0.5 m trolley touching the wall nearest to (x, y), if the corridor there is wide enough."""
    walls, mpp = site.walls(), site.meters_per_pixel
    best: tuple[float, float] | None = None  # (distance to the nearest wall, its direction)
    for angle in np.linspace(0.0, 2 * math.pi, 8, endpoint=False):
        for step in np.arange(0.05, 1.2, 0.05):
            px, py = x + step * math.cos(angle), y + step * math.sin(angle)
            col, row = int(px / mpp), int(py / mpp)
            if not (0 <= row < walls.shape[0] and 0 <= col < walls.shape[1]) or walls[row, col]:
                if best is None or step < best[0]:
                    best = (float(step), float(angle))
                break
    if best is None or best[0] > 0.9:
        return None
    distance, angle = best
    offset = distance - 0.30  # the trolley's near side 5 cm off the wall
    cx, cy = x + offset * math.cos(angle), y + offset * math.sin(angle)
    return Box(cx, cy, 1.0, 0.5, angle + math.pi / 2)

