"""The simulation's truth for a recording: the true pose, people, trolleys, collisions, clearance.

Read from the world as the recorder's pictures are taken (and written with the recorder's
batch); it never changes the world.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

from rdbot.record import picture
from rdbot.record.topics import Channels
from rdbot.sim.floor import Box


class TruthTap:
    """Logs a lock-step `Simulation`'s world (its `world` and `options.obstacles`) on the sim channels.

    `log` takes the world's numbers at once and hands their writing to `defer` (the recorder's).
    """

    def __init__(self, sim: Any, channels: Channels, defer: Callable[..., None]) -> None:
        self._sim = sim
        self._ch = channels
        self._defer = defer
        self._told = 0  # collisions already logged
        self._boxes = self._trolleys()  # parked at the start, they never move

    def metadata(self) -> dict[str, str]:
        """The run's seed, people and trolleys (x, y, length, width, θ), for the recording's metadata."""
        options = self._sim.options
        return {"seed": str(options.seed), "people": str(options.people),
                "trolleys": json.dumps(self._boxes)}

    def _trolleys(self) -> list[tuple[float, float, float, float, float]]:
        return [(b.x, b.y, b.length, b.width, b.theta) for b in self._sim.world.floor.obstacles
                if isinstance(b, Box)]

    def log(self, ns: int, scene: bool = True) -> None:
        """The truth at log time `ns`: its numbers, and with `scene` its 3D picture."""
        world = self._sim.world
        truth = world.truth
        people = [(p.x, p.y, p.radius_m) for p in world.people]
        new = world.collisions[self._told:]
        self._told = len(world.collisions)
        self._defer(self._write, ns, scene, truth.x, truth.y, truth.theta, people, new,
                    sum(world.wheel_speeds) / 2, world.battery_level, world.min_clearance_m, world.distance_m,
                    world.params.body.radius_m)

    def _write(self, ns: int, scene: bool, x: float, y: float, theta: float,
               people: list[tuple[float, float, float]], new: list[Any], speed: float, battery: float,
               clearance: float, distance: float, radius: float) -> None:
        ch = self._ch
        if scene:
            ch.sim_truth.log(picture.truth(ns, x, y, theta, people, self._boxes, radius), log_time=ns)
            ch.sim_pose.log(picture.pose_in_frame(ns, x, y, theta), log_time=ns)
        for c in new:
            text = f"collision with a {c.what.value} at ({c.x:.2f}, {c.y:.2f}) m, t = {c.time_s:.2f} s"
            ch.log.log(picture.log(ns, "error", "sim.collision", text), log_time=ns)
        gaps = [math.hypot(px - x, py - y) - r - radius for px, py, r in people]
        ch.sim_status.log({
            "x": x, "y": y, "theta": theta, "speed_mps": speed, "battery_pct": battery,
            "min_clearance_m": clearance if math.isfinite(clearance) else None,
            "nearest_person_m": min(gaps) if gaps else None,
            "collisions": [{"time_s": c.time_s, "x": c.x, "y": c.y, "what": c.what.value} for c in new],
            "distance_m": distance,
            "people": [(px, py) for px, py, _r in people],
        }, log_time=ns)
