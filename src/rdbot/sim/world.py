"""The simulated hospital floor with the robot in it: lock-step, virtual time, every noise source seeded.

    world = World(Floor(walls, 0.007378), Pose(2.0, 1.0, 0.0), markers=site_markers, people=6, seed=1)
    outputs = controller.tick(world.now, received, world.readings())
    world.step(0.005, outputs)            # apply the base's actuators, advance 5 ms
    world.truth, world.collisions, world.min_clearance_m, world.take_detections()

- `step(dt, outputs=None)`: applies `outputs` (wheels, hatch servo, LCD) if given, then advances
  the body, the people, the sensors and the battery by `dt` (0 < dt <= `max_step_s`, 10 ms):
  the people choose where to go (10 Hz), then `kernels.glide` moves everything in one compiled
  call, the body's motion integrated exactly over the step and swept for contact; the rangers and
  the camera sample at their own rates.
- `advance_to(t, outputs=None)`: the same over one span of any length up to `MAX_SPAN_S` (event
  stepping, `rdbot.run.lockstep`): the same physics, only fewer calls; `next_event_s` is when the
  rangers, the camera or the people are next due. The noise lives on a 5 ms grid from time 0
  (`glide.SAMPLE_S`) whatever the steps, so a run stepped either way is the same motion.
- `readings()`: the base's sensor sample now (`rdbot.base.hal.Readings`). Rangers and the
  battery gauge refresh at 20 Hz and hold their value between refreshes; the gyro is sampled
  every step.
- `take_detections()`: camera detections of the frames taken since the last call (a few Hz);
  `camera.stats` compares them with the truth. With `CameraParams.frames` the camera renders each
  frame and reads it with OpenCV (`rdbot.sim.frames`) instead of the geometric shortcut.
- `truth`: the true pose; `distance_m`: the true path length; `people`: snapshots of everyone.
- `collisions`: one `Collision` per contact episode of the robot's disc with a wall, an obstacle
  or a person (a contact ends when the gap opens beyond `contact_release_m`); the robot does not
  move into what it touches. `min_clearance_m`: the smallest gap seen (0 after a contact).
- Tray and hatch: `load_tray()` (staff), `take_tray()` (a patient; only when the hatch is open,
  i.e. the servo at `hatch_open_deg` or more), `button`; `lcd`: the two lines shown.
- Charger: `plug_in()` (only within `dock_reach_m` of the `dock`, the home pose), `unplug()`,
  `plugged_in`; while plugged in the battery charges at `BatteryParams.charge_w`. Driving out of
  the cable's reach pulls the plug.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from rdbot.base.hal import Outputs, Readings, WheelDrive, trusted_readings
from rdbot.geometry import Detection, Pose
from rdbot.sim.floor import Floor
from rdbot.sim.kernels import body, layout
from rdbot.sim.kernels.glide import SAMPLE_S, glide
from rdbot.sim.noise import streams
from rdbot.sim.robot import Battery, BatteryParams, BodyParams, Wheels
from rdbot.sim.scenery.people import Crowd, CrowdParams, Pedestrian, PersonView
from rdbot.sim.sensors import Camera, CameraParams, Gyro, GyroParams, MarkerLike, SonarParams, Sonars

SONAR_NAMES = ("left", "right", "front", "back")
_BLANK_LCD = (" " * 16, " " * 16)
MAX_SPAN_S = 0.25  # the longest span `advance_to` takes at once
_SPAN_CELLS = math.ceil(MAX_SPAN_S / SAMPLE_S) + 1  # the most cells of the noise grid a span begins
_DRAW_CELLS = 512  # cells of noise drawn at a time (the same draws, in the same order, as one by one)


@dataclass(frozen=True, slots=True)
class WorldParams:
    """Every figure of the simulated robot and its surroundings."""

    body: BodyParams = field(default_factory=BodyParams)
    battery: BatteryParams = field(default_factory=BatteryParams)
    sonar: SonarParams = field(default_factory=SonarParams)
    gyro: GyroParams = field(default_factory=GyroParams)
    camera: CameraParams = field(default_factory=CameraParams)
    crowd: CrowdParams = field(default_factory=CrowdParams)
    hatch_open_deg: float = 80.0
    servo_dps: float = 600.0  # MG90S: about 0.1 s per 60°
    max_step_s: float = 0.010
    contact_release_m: float = 0.01
    dock_reach_m: float = 0.5  # how far from the dock's pose the charger's cable reaches the robot

    def __post_init__(self) -> None:
        if not 0 < self.max_step_s <= 0.010:
            raise ValueError(f"WorldParams.max_step_s must be in (0, 0.010] s, got {self.max_step_s!r}")
        if not (self.servo_dps > 0 and self.contact_release_m >= 0):
            raise ValueError("WorldParams.servo_dps must be positive and contact_release_m 0 or more")
        if not self.dock_reach_m > 0:
            raise ValueError(f"WorldParams.dock_reach_m must be positive metres, got {self.dock_reach_m!r}")


def _camera(params: CameraParams) -> type[Camera]:
    """The geometric camera, or with `params.frames` the one that renders frames (OpenCV, loaded then)."""
    if not params.frames:
        return Camera
    from rdbot.sim.frames import FrameCamera

    return FrameCamera


class Contact(enum.Enum):
    """What the robot touched."""

    WALL = "wall"
    OBSTACLE = "obstacle"
    PERSON = "person"


_KINDS = {layout.WALL: Contact.WALL, layout.OBSTACLE: Contact.OBSTACLE, layout.PERSON: Contact.PERSON}


@dataclass(frozen=True, slots=True)
class Collision:
    """The start of one contact episode: when, where the robot's centre was, and what it touched."""

    time_s: float
    x: float
    y: float
    what: Contact


class World:
    """One robot on one floor among people; see the module docstring for the whole API."""

    def __init__(
        self,
        floor: Floor,
        start: Pose,
        *,
        markers: Iterable[MarkerLike] = (),
        params: WorldParams | None = None,
        seed: int = 0,
        people: int = 0,
        pedestrians: Iterable[Pedestrian] = (),
        dock: Pose | None = None,
    ) -> None:
        self.floor = floor
        self.params = params = WorldParams() if params is None else params
        noise = streams(seed, ("body", "sonar", "gyro", "camera", "crowd"))
        self._body_noise, self._gyro_noise = noise["body"], noise["gyro"]
        self._state = state = body.new_state()
        self._wheels = Wheels(params.body, noise["body"], state)
        self._battery = Battery(params.battery, state)
        self._sonars = Sonars(params.sonar, params.body.radius_m, noise["sonar"])
        self._gyro = Gyro(params.gyro, noise["gyro"], state)
        self._camera = _camera(params.camera)(params.camera, markers, noise["camera"])
        self._crowd = Crowd(floor, params.crowd, noise["crowd"], params.body.radius_m)
        radius = params.body.radius_m
        state[layout.RADIUS], state[layout.RELEASE] = radius, params.contact_release_m
        self.now = 0.0
        x, y = state[layout.X], state[layout.Y] = float(start.x), float(start.y)
        state[layout.THETA] = float(start.theta)
        room = floor.clearance(x, y) - radius
        if room < 0:
            raise ValueError(
                f"the robot cannot start at ({start.x:.2f}, {start.y:.2f}) m: its {radius} m disc "
                f"overlaps a wall or obstacle by {-room:.3f} m; pick a free start pose"
            )
        for plan in pedestrians:
            self._crowd.add(plan)
        self._crowd.populate(people, avoid=(x, y))
        self.collisions: list[Collision] = []
        self._speed = 0.0
        self.button = False
        self.dock = start if dock is None else dock
        self.plugged_in = False
        self._servo_target = 0.0
        self.servo_deg = 0.0
        self.lcd = _BLANK_LCD
        draws, at = self._gyro_noise.reserve(2)
        self._gyro_raw = body.gyro_reading(state, draws[at + 1])
        self._draws = np.zeros((0, layout.DRAWS))  # the coming cells' draws, one row a cell of the grid
        self._draw_row = 0
        self._samples = np.zeros((_SPAN_CELLS + 2, 2))  # the last step's gyro samples: (end s, raw)
        self._pieces = 0  # how many of them there are
        self._sonar_reach = radius + params.sonar.max_cm / 100.0  # from the robot's centre, m
        near = self._crowd.around(x, y, self._sonar_reach, 0.0)
        self._ranges = self._sonars.sample(floor, *self._pose(), near)
        self._gauge = round(self._battery.percent)  # the battery gauge, read with the rangers
        self._next_sonar = params.sonar.period_s
        self._frame_period = 1.0 / params.camera.rate_hz
        self._next_frame = 0.0
        self._detections: list[Detection] = []
        self._applied: Outputs | None = None
        self._scene = (floor.field.distances, floor.discs, floor.boxes)
        state[layout.CELL], state[layout.ACCEL] = floor.field.cell_m, params.crowd.accel_mps2
        state[layout.STEP] = SAMPLE_S  # the people step once a cell of the noise grid
        body.track(state, floor.scene, self._crowd.walkers, x, y)

    def _pose(self) -> tuple[float, float, float]:
        state = self._state
        return state.item(layout.X), state.item(layout.Y), state.item(layout.THETA)

    # -- actuators -----------------------------------------------------------------------------

    def drive(self, left: WheelDrive, right: WheelDrive) -> None:
        """Tell both motor drivers what to do until told otherwise."""
        if self._wheels.drive(left, right):
            self._battery.draw(self._wheels.load, self.plugged_in)

    def move_servo(self, deg: float) -> None:
        """Send the hatch servo toward `deg` (it gets there at its own speed)."""
        if not 0 <= deg <= 180:
            raise ValueError(f"servo angle must be in 0..180 degrees, got {deg!r}")
        self._servo_target = float(deg)

    def show(self, line1: str, line2: str) -> None:
        """Put two lines on the LCD."""
        self.lcd = (line1, line2)

    def apply(self, outputs: Outputs) -> None:
        """Apply one controller tick's actuator outputs (wheels, servo, LCD)."""
        self.drive(outputs.left, outputs.right)
        if outputs.servo_deg != self._servo_target:  # the same target again changes nothing
            self.move_servo(outputs.servo_deg)
        if outputs.lcd != self.lcd:
            self.show(*outputs.lcd)

    # -- time ----------------------------------------------------------------------------------

    def step(self, dt: float, outputs: Outputs | None = None) -> None:
        """Apply `outputs` if given, then advance everything by `dt` seconds (a fixed step): the body's
        motion over it integrated exactly and swept for contact (`kernels.glide`), as `advance_to`."""
        if not 0 < dt <= self.params.max_step_s:
            raise ValueError(f"dt must be in (0, {self.params.max_step_s}] s, got {dt!r}: use smaller steps")
        self._advance(dt, self.now + dt, outputs)

    def advance_to(self, until: float, outputs: Outputs | None = None) -> None:
        """Apply `outputs` if given, then advance everything to the time `until`, in one span (event
        stepping: no sensor, frame or person is due before it, see `next_event_s`). The body's motion
        over the span is integrated exactly and swept for contact (`kernels.glide`)."""
        span = until - self.now
        if not 0 < span <= MAX_SPAN_S:
            raise ValueError(f"advance_to: the span must be in (0, {MAX_SPAN_S}] s, got {span!r}")
        self._advance(span, until, outputs)

    @property
    def next_event_s(self) -> float:
        """When the world next does something of its own: the rangers' refresh, a camera frame, the
        people's next look round (the events `advance_to` must not step over)."""
        think = self._crowd.next_think_s
        if think <= self.now:  # due now: they look round as the next span begins
            think = self.now + self.params.crowd.think_s
        return min(self._next_sonar, self._next_frame, think)

    def _advance(self, dt: float, until: float, outputs: Outputs | None) -> None:
        if outputs is not None and outputs is not self._applied:
            self.apply(outputs)
            self._applied = outputs
        state = self._state
        crowd, floor, now = self._crowd, self.floor, self.now
        if now >= crowd.next_think_s:
            crowd.think(now, (*self._pose(), self._speed))
        if self.plugged_in and not self.at_dock:
            self.unplug()  # driven out of the cable's reach: the plug comes out
        row = self._draw_row
        if row + _SPAN_CELLS > len(self._draws):  # the rest, then fresh: the same draws
            self._draws, row = np.vstack((self._draws[row:], self._next_draws())), 0
        contact, self._gyro_raw, self._speed, self._draw_row, self._pieces = glide(
            state, self._draws, row, *self._scene, crowd.walkers, now, until, self._samples)
        if contact >= 0:
            self.collisions.append(Collision(now, float(state[layout.X]), float(state[layout.Y]),
                                             _KINDS[contact]))
        if self.servo_deg != self._servo_target:
            self._move_servo(dt)
        self.now = now = until
        if now >= self._next_sonar:
            self._next_sonar += self.params.sonar.period_s
            x, y, theta = self._pose()
            self._ranges = self._sonars.sample(floor, x, y, theta, crowd.around(x, y, self._sonar_reach, now))
            self._gauge = round(self._battery.percent)
        if now >= self._next_frame:
            self._next_frame += self._frame_period
            x, y, theta = self._pose()
            near = crowd.around(x, y, self._camera.reach_m, now)
            self._detections += self._camera.see(floor, x, y, theta, near)

    def _next_draws(self) -> np.ndarray:
        """The next _DRAW_CELLS cells' noise: each row the body's two draws, then the gyro's two."""
        body, body_at = self._body_noise.reserve(2 * _DRAW_CELLS)
        gyro, gyro_at = self._gyro_noise.reserve(2 * _DRAW_CELLS)
        return np.hstack((body[body_at : body_at + 2 * _DRAW_CELLS].reshape(_DRAW_CELLS, 2),
                          gyro[gyro_at : gyro_at + 2 * _DRAW_CELLS].reshape(_DRAW_CELLS, 2)))

    def _move_servo(self, dt: float) -> None:
        reach = self.params.servo_dps * dt
        gap = self._servo_target - self.servo_deg
        self.servo_deg = (
            self._servo_target if abs(gap) <= reach else self.servo_deg + math.copysign(reach, gap)
        )

    # -- sensors -------------------------------------------------------------------------------

    def readings(self) -> Readings:
        """What the base's sensors read now."""
        left, right, front, back = self._ranges
        return trusted_readings(left, right, front, back, self._gyro_raw, self.button, self._gauge)

    @property
    def ranges_cm(self) -> tuple[int, int, int, int]:
        """The rangers' held readings: left, right, front, back, whole cm."""
        return self._ranges

    @property
    def gyro_raw(self) -> int:
        """The gyro Z's raw reading over the last step or span."""
        return self._gyro_raw

    @property
    def gyro_samples(self) -> list[list[float]]:
        """The gyro Z's readings over the last step or span, one per piece of it on the noise grid, oldest
        first, each as [end time s, raw]: what the MPU6050's FIFO holds (`BaseController.tick` takes
        them, so a base ticked once a span integrates what one ticked every 5 ms does)."""
        return self._samples[: self._pieces].tolist()

    @property
    def gyro_bias_dps(self) -> float:
        """The gyro's true zero-rate offset now, °/s (what the base's calibration should find)."""
        return self._gyro.bias_dps

    @property
    def battery_pct(self) -> int:
        """The battery gauge: whole percent."""
        return round(self._battery.percent)

    @property
    def distance_m(self) -> float:
        """The true length of the path driven, m."""
        return float(self._state[layout.DISTANCE])

    @property
    def min_clearance_m(self) -> float:
        """The smallest gap seen between the robot's disc and anything, m (0 after a contact)."""
        return float(self._state[layout.MIN_GAP])

    @property
    def battery_level(self) -> float:
        """The battery's exact charge, percent."""
        return self._battery.percent

    @property
    def camera(self) -> Camera:
        """The phone camera (its `stats` compare what it reported with the truth)."""
        return self._camera

    def take_detections(self) -> list[Detection]:
        """The camera's detections since the previous call, oldest frame first."""
        seen, self._detections = self._detections, []
        return seen

    def disable_sonar(self, name: str) -> None:
        """Make one ranger ("left", "right", "front" or "back") never answer (reads 200, no echo)."""
        if name not in SONAR_NAMES:
            raise ValueError(f"sonar must be one of {', '.join(SONAR_NAMES)}, got {name!r}")
        self._sonars.disable(SONAR_NAMES.index(name))

    # -- the robot and the people --------------------------------------------------------------

    @property
    def truth(self) -> Pose:
        """The robot's true pose in the map frame."""
        return Pose(*self._pose())

    @property
    def wheel_speeds(self) -> tuple[float, float]:
        """The wheels' true speeds over the floor before slip, m/s (left, right)."""
        return self._wheels.speeds

    @property
    def people(self) -> tuple[PersonView, ...]:
        """Where everyone is and what they are doing."""
        return self._crowd.people

    def add_pedestrian(self, plan: Pedestrian) -> None:
        """Place one more person (raises ValueError if the place is not free)."""
        self._crowd.add(plan)

    # -- the charger at the dock ---------------------------------------------------------------

    @property
    def at_dock(self) -> bool:
        """True while the robot stands within the charger cable's reach of the dock (`dock_reach_m`)."""
        return self._from_dock() <= self.params.dock_reach_m

    def _from_dock(self) -> float:
        x, y, _ = self._pose()
        return math.hypot(x - self.dock.x, y - self.dock.y)

    def plug_in(self) -> None:
        """Someone plugs the charger in; the battery charges until `unplug()` or the robot drives off."""
        if not self.at_dock:
            away = self._from_dock()
            raise ValueError(
                f"the charger's cable reaches {self.params.dock_reach_m} m from the dock at "
                f"({self.dock.x:.2f}, {self.dock.y:.2f}) m and the robot is {away:.2f} m away: bring it home"
            )
        self.plugged_in = True
        self._battery.draw(self._wheels.load, True)

    def unplug(self) -> None:
        """Someone pulls the charger's plug (nothing happens if it is not plugged in)."""
        self.plugged_in = False
        self._battery.draw(self._wheels.load, False)

    # -- tray and hatch ------------------------------------------------------------------------

    @property
    def hatch_open(self) -> bool:
        """True while the servo stands at the unlocked angle (hatch_open_deg) or beyond."""
        return self.servo_deg >= self.params.hatch_open_deg

    def load_tray(self) -> None:
        """Staff put a tray on the payload button (staff can load whatever the hatch does)."""
        if self.button:
            raise ValueError("a tray is already on the payload button: take it before loading another")
        self.button = True

    def take_tray(self) -> bool:
        """A patient takes the tray; False (nothing happens) if there is none or the hatch is closed."""
        if not (self.button and self.hatch_open):
            return False
        self.button = False
        return True
