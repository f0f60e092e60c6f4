"""Driving the base without the brain: scripted commands over the in-memory byte link, into a real
BaseController ticking against a simulated World, with telemetry and ground truth recorded.

    world = World(floor, Pose(1.0, 1.1, 0.0), seed=1)
    run = drive_base(world, BaseController(), parse_script("0:FWD 0, 10:RIGHT 90"), duration_s=30)
    run.summary()     # distance, final true pose vs odometry, collisions, min clearance

Script times are seconds after the base is ready: `drive_base` first ticks the controller until
its gyro calibration is over (motion is refused before), sending heartbeats, then starts the
script. A heartbeat goes out whenever the wire has been silent for `heartbeat_s`, as a brain
would send, so the base's 3 s watchdog stays fed (pass None to let it trip).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from rdbot.base.controller import BaseController
from rdbot.geometry import Pose, wrap_angle
from rdbot.protocol import Action, Command, Decoder, LinkFaults, Telemetry, memory_pair
from rdbot.sim.hardware import step_base
from rdbot.sim.world import Collision, World

_SCRIPT_HELP = 'expected "TIME:ACTION [ARG], ..." such as "0:FWD 0, 10:RIGHT 90, 12:STOP"'
BOOT_LIMIT_S = 30.0


def parse_script(text: str) -> list[tuple[float, Command]]:
    """(time, Command) pairs from "0:FWD 0, 10:RIGHT 90, 12:FWD" (ARG defaults to 0), in time order."""
    script = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        when, colon, rest = item.partition(":")
        words = rest.split()
        if not colon or not 1 <= len(words) <= 2:
            raise ValueError(f"script item {item!r}: {_SCRIPT_HELP}")
        try:
            time_s = float(when)
        except ValueError:
            raise ValueError(f"script item {item!r}: time {when.strip()!r} is not seconds") from None
        if not (math.isfinite(time_s) and time_s >= 0):
            raise ValueError(f"script item {item!r}: time must be 0 or more seconds")
        name = words[0].upper()
        if name not in Action.__members__:
            names = ", ".join(Action.__members__)
            raise ValueError(f"script item {item!r}: unknown action {words[0]!r}; one of {names}")
        try:
            arg = int(words[1]) if len(words) == 2 else 0
            script.append((time_s, Command(Action[name], arg)))
        except ValueError as exc:
            raise ValueError(f"script item {item!r}: bad argument: {exc}") from None
    return sorted(script, key=lambda pair: pair[0])


@dataclass(frozen=True, slots=True)
class Sample:
    """One telemetry packet as the brain decoded it, with the true and dead-reckoned poses at arrival."""

    time_s: float
    telemetry: Telemetry
    truth: Pose
    odometry: Pose


@dataclass(frozen=True, slots=True)
class BaseRun:
    """What `drive_base` recorded. Times are world seconds; the script started at `start_s`."""

    start_s: float
    end_s: float
    commands: tuple[tuple[float, Command], ...]
    samples: tuple[Sample, ...]
    collisions: tuple[Collision, ...]
    min_clearance_m: float
    distance_m: float
    odometry_distance_m: float
    start: Pose
    final_truth: Pose
    final_odometry: Pose

    def summary(self) -> dict[str, object]:
        """A JSON-able digest: distance, final true pose vs odometry, collisions, min clearance."""
        truth, odo = self.final_truth, self.final_odometry
        return {
            "duration_s": round(self.end_s - self.start_s, 3),
            "distance_m": round(self.distance_m, 3),
            "odometry_distance_m": round(self.odometry_distance_m, 3),
            "final_truth": _pose_dict(truth),
            "final_odometry": _pose_dict(odo),
            "odometry_error_m": round(truth.distance_to(odo), 3),
            "odometry_error_deg": round(math.degrees(math.remainder(odo.theta - truth.theta, math.tau)), 2),
            "collisions": [
                {"time_s": round(c.time_s - self.start_s, 3), "x": round(c.x, 3), "y": round(c.y, 3),
                 "what": c.what.value}
                for c in self.collisions
            ],
            "min_clearance_m": round(self.min_clearance_m, 3),
            "telemetry_packets": len(self.samples),
            "obstacle_events": sum(
                1 for a, b in zip(self.samples, self.samples[1:], strict=False)
                if b.telemetry.event == 1 and a.telemetry.event != 1
            ),
        }


def _pose_dict(pose: Pose) -> dict[str, float]:
    angle = math.degrees(wrap_angle(pose.theta))
    return {"x": round(pose.x, 3), "y": round(pose.y, 3), "angle_deg": round(angle, 2)}


class _DeadReckoning:
    """The brain's view of the pose from telemetry alone: Δ distance along the IMU heading."""

    def __init__(self, start: Pose) -> None:
        self.pose = start
        self.distance_m = 0.0
        self._theta0 = start.theta
        self._imu = 0
        self._turns = 0

    def update(self, packet: Telemetry) -> Pose:
        step = packet.imu_deg - self._imu
        self._turns += (step < -32768) - (step > 32767)
        self._imu = packet.imu_deg
        theta = self._theta0 + math.radians(packet.imu_deg + 65536 * self._turns)
        d = packet.delta_cm / 100.0
        self.distance_m += abs(d)
        self.pose = Pose(self.pose.x + d * math.cos(theta), self.pose.y + d * math.sin(theta), theta)
        return self.pose


def drive_base(
    world: World,
    controller: BaseController,
    commands: Iterable[tuple[float, Command]],
    duration_s: float,
    *,
    step_s: float = 0.005,
    heartbeat_s: float | None = 1.0,
    faults: LinkFaults | None = None,
    link_seed: int = 0,
    on_step: Callable[[float, World], None] | None = None,
) -> BaseRun:
    """Run the script for `duration_s` seconds after the base is ready, and record what happened.

    `on_step(script_time, world)` is called after every step (to load a tray, move a person...).
    """
    if not (isinstance(duration_s, int | float) and math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be a positive number of seconds, got {duration_s!r}")
    if heartbeat_s is not None and not heartbeat_s > 0:
        raise ValueError(f"heartbeat_s must be positive or None, got {heartbeat_s!r}")
    pending = sorted(commands, key=lambda pair: pair[0])
    brain, base = memory_pair(lambda: world.now, faults=faults, seed=link_seed)
    decoder = Decoder(Telemetry)
    heartbeat = Command(Action.HEARTBEAT).to_bytes()
    beat = math.inf if heartbeat_s is None else heartbeat_s
    last_sent = -math.inf
    while not controller.calibrated:  # boot: the base refuses motion until its gyro is calibrated
        if world.now > BOOT_LIMIT_S:
            raise RuntimeError(f"the base did not finish its gyro calibration within {BOOT_LIMIT_S} s")
        if world.now - last_sent >= beat:
            brain.write(heartbeat)
            last_sent = world.now
        step_base(controller, world, base, step_s)
        decoder.feed(brain.read())  # telemetry of the boot is not recorded
    start_s = world.now
    reckoning = _DeadReckoning(world.truth)
    samples: list[Sample] = []
    sent: list[tuple[float, Command]] = []
    index = 0
    next_at = start_s + pending[0][0] if pending else math.inf
    until_s = start_s + duration_s - 1e-9
    while world.now < until_s:
        now = world.now
        while now >= next_at - 1e-9:
            command = pending[index][1]
            brain.write(command.to_bytes())
            sent.append((now, command))
            last_sent = now
            index += 1
            next_at = start_s + pending[index][0] if index < len(pending) else math.inf
        if now - last_sent >= beat:
            brain.write(heartbeat)
            last_sent = now
        step_base(controller, world, base, step_s)
        arrived = brain.read()
        if arrived:
            for packet in decoder.feed(arrived):
                samples.append(Sample(world.now, packet, world.truth, reckoning.update(packet)))
        if on_step is not None:
            on_step(world.now - start_s, world)
    return BaseRun(
        start_s=start_s,
        end_s=world.now,
        commands=tuple(sent),
        samples=tuple(samples),
        collisions=tuple(world.collisions),
        min_clearance_m=world.min_clearance_m,
        distance_m=world.distance_m,
        odometry_distance_m=reckoning.distance_m,
        start=samples[0].truth if samples else world.truth,
        final_truth=world.truth,
        final_odometry=reckoning.pose,
    )
