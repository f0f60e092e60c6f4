"""The simulation's truth for a recording: the true pose, people, trolleys, collisions, clearance.

Read from the world as the recorder's pictures are taken; it never changes the world.
"""

from __future__ import annotations

import json
import math
from typing import Any

from rdbot.record import picture
from rdbot.record.topics import Channels
from rdbot.sim.floor import Box


class TruthTap:
    """Logs a lock-step `Simulation`'s world (its `world` and `options.obstacles`) on the sim channels."""

    def __init__(self, sim: Any, channels: Channels) -> None:
        self._sim = sim
        self._ch = channels
        self._told = 0  # collisions already logged

    def metadata(self) -> dict[str, str]:
        """The run's seed, people and trolleys (x, y, length, width, θ), for the recording's metadata."""
        options = self._sim.options
        return {"seed": str(options.seed), "people": str(options.people),
                "trolleys": json.dumps(self._trolleys())}

    def _trolleys(self) -> list[tuple[float, float, float, float, float]]:
        return [(b.x, b.y, b.length, b.width, b.theta) for b in self._sim.world.floor.obstacles
                if isinstance(b, Box)]

    def log(self, ns: int, scene: bool = True) -> None:
        """The truth at log time `ns`: its numbers, and with `scene` its 3D picture."""
        world, ch = self._sim.world, self._ch
        truth = world.truth
        radius = world.params.body.radius_m
        people = [(p.x, p.y, p.radius_m) for p in world.people]
        gaps = [math.hypot(px - truth.x, py - truth.y) - r - radius for px, py, r in people]
        if scene:
            drawn = picture.truth(ns, truth.x, truth.y, truth.theta, people, self._trolleys(), radius)
            ch.sim_truth.log(drawn, log_time=ns)
            ch.sim_pose.log(picture.pose_in_frame(ns, truth.x, truth.y, truth.theta), log_time=ns)
        new = world.collisions[self._told:]
        self._told = len(world.collisions)
        for c in new:
            text = f"collision with a {c.what.value} at ({c.x:.2f}, {c.y:.2f}) m, t = {c.time_s:.2f} s"
            ch.log.log(picture.log(ns, "error", "sim.collision", text), log_time=ns)
        clearance = world.min_clearance_m
        ch.sim_status.log({
            "x": truth.x, "y": truth.y, "theta": truth.theta,
            "speed_mps": sum(world.wheel_speeds) / 2, "battery_pct": world.battery_level,
            "min_clearance_m": clearance if math.isfinite(clearance) else None,
            "nearest_person_m": min(gaps) if gaps else None,
            "collisions": [{"time_s": c.time_s, "x": c.x, "y": c.y, "what": c.what.value} for c in new],
            "distance_m": world.distance_m,
            "people": [(px, py) for px, py, _r in people],
        }, log_time=ns)
