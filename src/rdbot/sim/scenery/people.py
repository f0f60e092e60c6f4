"""Pedestrians: people who walk the corridors between free places, pause, step aside, sometimes block.

    crowd = Crowd(floor, CrowdParams(), noise, robot_radius_m=0.22)
    crowd.populate(6, avoid=(x, y))           # six wanderers, none near the robot's start
    crowd.add(Pedestrian(5.0, 0.4, route=((5.0, 1.2),), yields=False))   # a scripted one

Wanderers walk between the crowd's places (`places` free spots, drawn once): each picks one at
random and heads there down its distance field over a 20 cm grid kept a body-width off the walls
(`routes.WalkGrid`: no path search, the field is computed once per place and kept), at their own
pace, then pauses, and starts again. A person
with a route walks it and then stands. Everyone speeds up and slows down smoothly (bounded
acceleration, never a jump), never walks through a wall or an obstacle, and never walks into the
robot.

People see the robot and keep a personal distance from its body (`personal_m`): every `think_s`
each one foresees, over the next `reach_s`, where they will be (their acceleration bounded) and
where the robot will be (going on as it goes, or setting off at `robot_expected_mps` if it
stands), and if their own way would come too close they take the choice nearest their way that
does not: slowing down, waiting, stepping aside, walking along its side or backing away. So
nobody lingers in the blind corners diagonally ahead of it, which its four rangers cannot see.
A non-yielding person (`yield_chance`, or `yields=False`) instead steps square into its path
while it is 0.6 to 1.5 m away, where its front ranger sees them, and stands there for a while
(`block_s`) before giving way; caught beside its front, out of the ranger's sight, they give way.
People do not avoid one another. Each think costs O(people): `kernels.minds.routine` settles at
once everyone with nothing new to decide (far from the robot, or near it and already yielding or
behind it: their foresight compiled too), and only the others go through the rules here; the
robot's sensors meet only the people near it (`around`, a `cells.CellList` rebuilt at each think).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rdbot.sim.floor import Floor
from rdbot.sim.kernels import foresight, layout, minds
from rdbot.sim.noise import NoiseStream
from rdbot.sim.scenery.cells import CellList
from rdbot.sim.scenery.routes import WalkGrid


class Activity(enum.Enum):
    """What a person is doing."""

    WAITING = "waiting"  # not started yet (scripted start time)
    WALKING = "walking"
    PAUSED = "paused"
    BLOCKING = "blocking"  # standing in the robot's way on purpose
    STANDING = "standing"  # a scripted route is over


@dataclass(frozen=True, slots=True)
class CrowdParams:
    """How people walk and behave around the robot."""

    radius_m: float = 0.22
    speed_mps: tuple[float, float] = (0.9, 1.4)  # each wanderer's own pace, drawn in this range
    accel_mps2: float = 1.5
    pause_s: tuple[float, float] = (1.0, 6.0)
    think_s: float = 0.1  # how often each person looks around and chooses a velocity
    notice_m: float = 3.0  # the robot is taken into account within this distance
    side_speed_mps: float = 0.7  # the least pace of someone getting out of the robot's way
    passing_gap_m: float = 0.2  # the robot's path: its body and this much on either side
    personal_m: float = 0.15  # the least gap people keep to the robot's body (a 1.8 m corridor leaves 0.24 m)
    robot_expected_mps: float = 0.3  # people keep clear of a robot's way forward even while it stands still
    reach_s: float = 1.5  # how far ahead people foresee where they and the robot will be
    yield_chance: float = 0.85  # chance a person steps aside rather than blocking, per encounter
    block_s: tuple[float, float] = (2.0, 8.0)
    block_from_m: float = 0.6  # a blocker steps in front only while the robot's body is farther than this
    block_within_m: float = 1.5  # and its centre nearer than this
    grid_m: float = 0.20
    waypoint_m: float = 0.3
    places: int = 12  # how many places the wanderers walk between (drawn once, at random, per crowd)

    def __post_init__(self) -> None:
        for name in ("radius_m", "accel_mps2", "think_s", "notice_m", "side_speed_mps", "grid_m",
                     "waypoint_m", "personal_m", "robot_expected_mps", "reach_s", "block_from_m",
                     "block_within_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"CrowdParams.{name} must be positive, got {getattr(self, name)!r}")
        for name in ("speed_mps", "pause_s", "block_s"):
            low, high = getattr(self, name)
            if not 0 <= low <= high:
                raise ValueError(f"CrowdParams.{name} must be a (low, high) range with 0 <= low <= high")
        if isinstance(self.places, bool) or not isinstance(self.places, int) or self.places < 1:
            raise ValueError(f"CrowdParams.places must be a whole number, 1 or more, got {self.places!r}")
        if not 0 <= self.yield_chance <= 1:
            raise ValueError(f"CrowdParams.yield_chance must be in 0..1, got {self.yield_chance!r}")


@dataclass(frozen=True, slots=True)
class Pedestrian:
    """A person to place: start point, and a fixed route (then stand) or none (wander at random).

    `yields`: True always steps aside, False always blocks first, None decides at each encounter
    (CrowdParams.yield_chance). `start_s`: the person stands still until then.
    """

    x: float
    y: float
    route: tuple[tuple[float, float], ...] = ()
    speed_mps: float = 1.2
    yields: bool | None = None
    start_s: float = 0.0

    def __post_init__(self) -> None:
        points = [(self.x, self.y), *self.route]
        if not all(len(p) == 2 and all(math.isfinite(v) for v in p) for p in points):
            raise ValueError(f"Pedestrian: x, y and every route point must be finite metres, got {points}")
        if not self.speed_mps > 0:
            raise ValueError(f"Pedestrian.speed_mps must be positive, got {self.speed_mps!r}")
        if not self.start_s >= 0:
            raise ValueError(f"Pedestrian.start_s must be 0 or more seconds, got {self.start_s!r}")


@dataclass(frozen=True, slots=True)
class PersonView:
    """Where a person is and what they are doing: position and velocity in m and m/s."""

    x: float
    y: float
    vx: float
    vy: float
    radius_m: float
    activity: Activity


_CODES = {Activity.WAITING: layout.A_WAITING, Activity.WALKING: layout.A_WALKING,
          Activity.PAUSED: layout.A_PAUSED, Activity.BLOCKING: layout.A_BLOCKING,
          Activity.STANDING: layout.A_STANDING}  # the activities as `minds` holds them
_ENCOUNTERS = {None: -1.0, True: 1.0, False: 0.0}
_STEP_IN_MPS = 0.4  # how fast a blocker steps square in front of the robot
_CELL_M = 2.0  # the people's cell list: about the reach of the robot's rangers and camera


class _Sight(NamedTuple):
    """The robot as people see it at a think: where, its heading, the velocity they expect of it."""

    x: float
    y: float
    cos: float
    sin: float
    going_x: float  # its velocity, or, standing still, robot_expected_mps ahead
    going_y: float
    speed: float  # its own, m/s (< 0: backing)


class _Person:
    __slots__ = ("plan", "speed", "route", "fresh", "leg", "activity", "until", "encounter", "stuck_since",
                 "last_x", "last_y")

    def __init__(self, plan: Pedestrian) -> None:
        self.plan = plan
        self.speed = plan.speed_mps
        self.route: list[tuple[float, float]] = list(plan.route)
        self.fresh = True  # a new route, not yet in the crowd's `routes` array
        self.leg = 0
        self.activity = Activity.WAITING
        self.until = plan.start_s
        self.encounter: bool | None = None  # this encounter's choice: True yield, False block
        self.stuck_since = 0.0
        self.last_x = plan.x
        self.last_y = plan.y


class Crowd:
    """Every person in the world: `think` chooses where each wants to go; `walkers` (one row a person,
    columns `kernels.layout.DISC_X`...: their disc, velocity, wanted velocity, how near each comes to
    the robot's centre, clearance known; views `velocities`, `wanted`) is the array
    `kernels.glide` moves them in."""

    def __init__(self, floor: Floor, params: CrowdParams, noise: NoiseStream, robot_radius_m: float) -> None:
        self.floor = floor
        self._touch_m = robot_radius_m + params.radius_m  # centre to centre, a person touching the robot
        self._keep_off_m = self._touch_m + 0.02  # how close anyone steps to the robot
        self.params = params
        self._noise = noise
        self._people: list[_Person] = []
        self.walkers = np.zeros((0, layout.WALKER_COLUMNS))
        self._minds = np.zeros((0, layout.MIND_COLUMNS))  # what `kernels.minds.routine` reads of each
        self._routes = np.zeros((0, 16, 2))  # the corners of each one's way (x, y; room grows as needed)
        self._flags = np.zeros(0, dtype=np.bool_)  # who needs the rules below at this think
        self._cells = CellList(floor.width_m, _CELL_M)  # rebuilt at every think
        self._fastest = max(params.side_speed_mps, _STEP_IN_MPS)  # nobody walks faster than this, m/s
        self._binned = 0  # how many people the cell list holds
        self._manner = np.empty(layout.MANNER_SIZE)  # how they foresee the robot (kernels.foresight)
        self._manner[layout.M_ACCEL], self._manner[layout.M_REACH] = params.accel_mps2, params.reach_s
        self._manner[layout.M_TOUCH], self._manner[layout.M_PERSONAL] = self._touch_m, params.personal_m
        self._manner[layout.M_ROOM] = params.radius_m + 0.02
        self.next_think_s = 0.0  # when everyone looks around again
        self._grid = WalkGrid(floor, params.radius_m, params.grid_m)
        self._places: list[tuple[float, float]] = []  # where wanderers go, drawn when first needed

    def add(self, plan: Pedestrian) -> None:
        """Place one person; raises ValueError if they would stand inside a wall or an obstacle."""
        room = self.floor.clearance(plan.x, plan.y)
        if room < self.params.radius_m:
            raise ValueError(
                f"a pedestrian at ({plan.x:.2f}, {plan.y:.2f}) m would overlap a wall or obstacle "
                f"(clearance {room:.2f} m < body radius {self.params.radius_m} m): pick a free place"
            )
        person = _Person(plan)
        self._people.append(person)
        row = np.zeros((1, layout.WALKER_COLUMNS))
        row[0, layout.DISC_X], row[0, layout.DISC_Y] = plan.x, plan.y
        row[0, layout.DISC_R] = self.params.radius_m
        row[0, layout.KEEP_OFF], row[0, layout.ROOM] = self._keep_off_m, -math.inf
        self.walkers = np.vstack([self.walkers, row])
        self._minds = np.vstack([self._minds, np.zeros((1, layout.MIND_COLUMNS))])
        self._routes = np.concatenate([self._routes, np.zeros((1, *self._routes.shape[1:]))])
        self._flags = np.zeros(len(self._people), dtype=np.bool_)
        self._minds[-1, layout.MIND_SPEED] = person.speed
        self._fastest = max(self._fastest, person.speed)
        self._minds[-1, layout.MIND_SCRIPTED] = float(bool(plan.route))
        self._store(person, len(self._people) - 1)

    def _store(self, person: _Person, k: int) -> None:
        """Write what `kernels.minds.routine` reads of `person` into their row of `_minds`."""
        mind = self._minds[k]
        mind[layout.MIND_ACTIVITY], mind[layout.MIND_UNTIL] = _CODES[person.activity], person.until
        if person.fresh:
            self._store_route(person.route, k)
            person.fresh = False
        mind[layout.MIND_LEG], mind[layout.MIND_LEGS] = person.leg, len(person.route)
        mind[layout.MIND_LAST_X], mind[layout.MIND_LAST_Y] = person.last_x, person.last_y
        mind[layout.MIND_STUCK_SINCE] = person.stuck_since
        mind[layout.MIND_ENCOUNTER] = _ENCOUNTERS[person.encounter]

    def _store_route(self, route: list[tuple[float, float]], k: int) -> None:
        """Write a new route into row k of `_routes`, making room for it if it is the longest yet."""
        room = self._routes.shape[1]
        if len(route) > room:
            grown = np.zeros((len(self._routes), max(len(route), 2 * room), 2))
            grown[:, :room] = self._routes
            self._routes = grown
        if route:
            self._routes[k, : len(route)] = route

    def _load(self, person: _Person, k: int) -> None:
        """Take back what `kernels.minds.routine` changed of `person`: the corner they head for, their
        headway and encounter."""
        mind = self._minds[k]
        person.leg = int(mind.item(layout.MIND_LEG))
        person.last_x, person.last_y = mind.item(layout.MIND_LAST_X), mind.item(layout.MIND_LAST_Y)
        person.stuck_since, encounter = mind.item(layout.MIND_STUCK_SINCE), mind.item(layout.MIND_ENCOUNTER)
        person.encounter = None if encounter < 0 else encounter > 0

    def around(self, x: float, y: float, reach_m: float, now: float) -> np.ndarray:
        """The walkers' rows (a copy) of everyone whose body comes within `reach_m` of (x, y) at `now`:
        what the robot's sensors there can meet (found through the cell list, not by measuring all)."""
        if self._binned != len(self._people):
            self._cells.rebuild(self.walkers, now, self._fastest)
            self._binned = len(self._people)
        return self.walkers[self._cells.near(self.walkers, x, y, reach_m + self.params.radius_m, now)]

    @property
    def velocities(self) -> np.ndarray:
        """Everyone's velocity, m/s (a view of `walkers`)."""
        return self.walkers[:, layout.VX : layout.VY + 1]

    @property
    def wanted(self) -> np.ndarray:
        """The velocity each wants, m/s (a view of `walkers`)."""
        return self.walkers[:, layout.WANT_X : layout.WANT_Y + 1]

    def populate(self, count: int, avoid: tuple[float, float], keep_away_m: float = 1.5) -> None:
        """Add `count` wanderers at random free places, none within `keep_away_m` of `avoid`."""
        if count < 0:
            raise ValueError(f"the number of pedestrians must be 0 or more, got {count}")
        if count and not self._grid.places:
            raise ValueError("this floor has no place wide enough for a pedestrian to walk")
        low, high = self.params.speed_mps
        added = 0
        for _ in range(100 * count):
            if added == count:
                return
            x, y = self._random_place()
            if math.hypot(x - avoid[0], y - avoid[1]) < keep_away_m:
                continue
            speed = low + (high - low) * self._noise.uniform()
            self.add(Pedestrian(x, y, speed_mps=speed))
            added += 1
        if added < count:
            raise ValueError(
                f"room for only {added} of {count} pedestrians more than {keep_away_m} m from the robot: "
                "ask for fewer, or use a larger floor"
            )

    def _random_place(self) -> tuple[float, float]:
        return self._grid.place(int(self._noise.uniform() * self._grid.places))

    def _plan_route(self, person: _Person, x: float, y: float) -> None:
        """A wanderer's way to one of the crowd's places, chosen at random (up to five tries for one
        they can reach from here); none: they pause."""
        if not self._places:
            self._places = [self._random_place() for _ in range(self.params.places)]
        for _ in range(5):
            goal = self._places[int(self._noise.uniform() * len(self._places))]
            person.route, person.fresh = self._grid.route(goal, x, y), True
            if person.route:
                break
        person.leg = 0

    @property
    def people(self) -> tuple[PersonView, ...]:
        """A snapshot of everyone."""
        return tuple(
            PersonView(w[layout.DISC_X], w[layout.DISC_Y], w[layout.VX], w[layout.VY], w[layout.DISC_R],
                       p.activity)
            for p, w in zip(self._people, self.walkers.tolist(), strict=True)
        )

    def think(self, now: float, robot: tuple[float, float, float, float]) -> None:
        """Everyone looks around and chooses the velocity they want, the robot at (x, y, θ) driving at v m/s
        (< 0: back); due again at `next_think_s`. `kernels.glide` moves them toward it, a step a 5 ms cell."""
        self.next_think_s = now + self.params.think_s
        if not self._people:
            return
        self._cells.rebuild(self.walkers, now, self._fastest)
        self._binned = len(self._people)
        p, walkers = self.params, self.walkers
        rx, ry, rth, speed = robot
        hx, hy = math.cos(rth), math.sin(rth)
        going = speed if speed < 0 else max(speed, p.robot_expected_mps)  # a robot standing still will go on
        seen = _Sight(rx, ry, hx, hy, going * hx, going * hy, speed)
        if not minds.routine(walkers, self._minds, self._routes, seen[:6], now, p.waypoint_m, p.notice_m,
                             p.side_speed_mps, self._manner, self.floor.scene, self._flags):
            return
        for k in np.flatnonzero(self._flags).tolist():
            person = self._people[k]
            self._load(person, k)
            w = walkers[k]
            x, y = w.item(layout.DISC_X), w.item(layout.DISC_Y)
            velocity = w.item(layout.VX), w.item(layout.VY)
            w[layout.WANT_X], w[layout.WANT_Y] = self._think(person, x, y, velocity, now, seen)
            self._store(person, k)

    def _span(self, bounds: tuple[float, float]) -> float:
        low, high = bounds
        return low + (high - low) * self._noise.uniform()

    def _think(self, person: _Person, x: float, y: float, velocity: tuple[float, float], now: float,
               robot: _Sight) -> tuple[float, float]:
        if person.activity in (Activity.WAITING, Activity.PAUSED) and now >= person.until:
            person.activity = Activity.WALKING
            person.stuck_since = now
            if not person.plan.route:
                self._plan_route(person, x, y)
        if person.activity is Activity.BLOCKING and now >= person.until:
            person.activity, person.encounter = Activity.WALKING, True
        walk = self._route_velocity(person, x, y, now) if person.activity is Activity.WALKING else (0.0, 0.0)
        return self._around_robot(person, x, y, velocity, walk, now, robot)

    def _route_velocity(self, person: _Person, x: float, y: float, now: float) -> tuple[float, float]:
        while person.leg < len(person.route):
            tx, ty = person.route[person.leg]
            dist = math.hypot(tx - x, ty - y)
            if dist > self.params.waypoint_m:
                if math.hypot(x - person.last_x, y - person.last_y) > minds.HEADWAY_M:
                    person.last_x, person.last_y, person.stuck_since = x, y, now
                elif now - person.stuck_since > minds.STUCK_S and not person.plan.route:
                    self._plan_route(person, x, y)
                    person.stuck_since = now
                    return 0.0, 0.0
                return person.speed * (tx - x) / dist, person.speed * (ty - y) / dist
            person.leg += 1
        if person.plan.route:
            person.activity = Activity.STANDING
        else:
            person.activity = Activity.PAUSED
            person.until = now + self._span(self.params.pause_s)
        return 0.0, 0.0

    def _around_robot(
        self, person: _Person, x: float, y: float, velocity: tuple[float, float], walk: tuple[float, float],
        now: float, robot: _Sight,
    ) -> tuple[float, float]:
        """What a person wants to do, from their velocity and `walk`, the robot as they see it."""
        p = self.params
        rx, ry, hx, hy, going_x, going_y, speed = robot
        relx, rely = x - rx, y - ry
        if math.hypot(relx, rely) > p.notice_m:
            person.encounter = None
            return walk
        ahead = relx * hx + rely * hy
        lateral = hx * rely - hy * relx  # > 0: on the robot's right
        if person.encounter is None and ahead > 0:
            chance = p.yield_chance if person.plan.yields is None else float(person.plan.yields)
            person.encounter = self._noise.uniform() < chance
        if person.encounter is False and speed >= 0:
            if self._blocks(person, ahead, lateral, now):
                if person.activity is Activity.STANDING:
                    return 0.0, 0.0
                shift = -math.copysign(min(_STEP_IN_MPS, 2 * abs(lateral)), lateral)  # before its ranger
                return -hy * shift, hx * shift
            if ahead > p.block_within_m and abs(lateral) < self._touch_m + p.passing_gap_m:
                return walk  # in its path and coming to stand there
        return foresight.choose((x, y, *velocity), walk, max(person.speed, p.side_speed_mps),
                                (rx, ry, going_x, going_y), self._manner, self.floor.scene)

    def _blocks(self, person: _Person, ahead: float, lateral: float, now: float) -> bool:
        """Whether a person who chose not to yield stands in the robot's way now (starting or going on)."""
        p = self.params
        if person.activity is Activity.BLOCKING or person.activity is Activity.STANDING:
            if abs(lateral) < p.radius_m:  # seen by its front ranger: it stops in time
                return True
            far = math.hypot(ahead, lateral) - self._touch_m > p.block_from_m
            if person.activity is Activity.BLOCKING and far:  # still on their way in front of it
                return True
            person.encounter = True  # caught beside its front, out of the ranger's sight: give way after all
            if person.activity is Activity.BLOCKING:
                person.activity = Activity.WALKING
            return False
        lane = abs(lateral) < self._touch_m + p.passing_gap_m
        if lane and self._touch_m + p.block_from_m < ahead < p.block_within_m:
            person.activity = Activity.BLOCKING
            person.until = now + self._span(p.block_s)
            return True
        return False
