"""The Arduino's role played by the simulator, in real time on a serial port (`rdbot base`).

`run_virtual_base` is the Arduino's role played by the simulator: the base controller and the
simulated robot in real time (or `speed` times faster) on a serial device, the phone camera
posting its detections to the brain's `GET /aruco` as the real phone does, and the ward's hands
putting trays on at the kitchen and taking them out at the room. Each collision of the simulated
robot is printed as it happens (`COLLISION_LINE`), for whoever watches the base (the soak does).
"""

from __future__ import annotations

import json
import math
import queue
import threading
import time
import urllib.parse
import urllib.request
from collections.abc import Callable
from pathlib import Path

from rdbot.base.controller import BaseConfig, BaseController
from rdbot.base.hal import Controller, run_once
from rdbot.base.simavr import SimavrBase
from rdbot.geometry import Detection
from rdbot.protocol import SerialLink
from rdbot.run.actors import WardHands
from rdbot.sim.floor import Floor
from rdbot.sim.hardware import sim_hardware
from rdbot.sim.world import World
from rdbot.sites import Site


class CameraUplink:
    """Posts detections to the brain's GET /aruco from a background thread, as the phone does."""

    def __init__(self, url: str, token: str | None) -> None:
        self._url = url
        self._token = token
        self._queue: queue.Queue[Detection] = queue.Queue(maxsize=100)
        self.sent = 0
        self.failed = 0
        threading.Thread(target=self._run, name="camera-uplink", daemon=True).start()

    def send(self, detection: Detection) -> None:
        """Queue one detection (dropped if the brain is far behind)."""
        try:
            self._queue.put_nowait(detection)
        except queue.Full:
            self.failed += 1

    def _run(self) -> None:
        while True:
            d = self._queue.get()
            params = {"id": d.marker_id}
            if d.range_m is not None and d.bearing is not None:
                params |= {"range": round(d.range_m, 4), "bearing": round(math.degrees(d.bearing), 3)}
                if d.yaw is not None:
                    params["yaw"] = round(math.degrees(d.yaw), 3)
            if self._token:
                params["token"] = self._token
            try:
                with urllib.request.urlopen(f"{self._url}?{urllib.parse.urlencode(params)}", timeout=2) as r:
                    json.loads(r.read() or b"{}")
                self.sent += 1
            except (OSError, ValueError):
                self.failed += 1

COLLISION_LINE = "collision at {time_s:.2f} s simulated: the robot at ({x:.2f}, {y:.2f}) m touched a {what}"
"""What `run_virtual_base` says of each collision (its simulated time, where, what was touched)."""


def run_virtual_base(
    site: Site,
    link: SerialLink,
    *,
    camera_url: str | None,
    camera_token: str | None = None,
    seed: int = 0,
    people: int = 0,
    speed: float = 1.0,
    step_s: float = 0.005,
    duration_s: float | None = None,
    firmware: Path | None = None,
    on_ready: Callable[[str], None] = print,
    on_collision: Callable[[str], None] | None = None,
) -> World:
    """Drive the simulated robot with the base on `link`, paced to the wall clock.

    The base is the Python base controller, or with `firmware` (an AVR ELF) that firmware running
    in simavr (`rdbot.base.simavr.SimavrBase`), its own clock paced like the world's. `on_ready`
    is told the base is ready; `on_collision` (by default `on_ready` too) each collision (`COLLISION_LINE`).
    """
    home = site.markers[site.kitchen_marker].pose
    world = World(Floor(site.walls(), site.meters_per_pixel), home, markers=site.markers.values(),
                  seed=seed, people=people)
    base: Controller = (BaseController(BaseConfig.from_settings(site.base_settings)) if firmware is None
                        else SimavrBase(firmware))
    hardware = sim_hardware(world)
    hands = WardHands(world, home)
    camera = CameraUplink(camera_url, camera_token) if camera_url else None
    which = "" if firmware is None else f", firmware {firmware} in simavr"
    on_ready(f"virtual base ready on {link.name} (seed {seed}, {people} people, speed {speed}x{which})")
    start = time.monotonic()
    told, say = 0, on_collision or on_ready  # collisions said so far
    try:
        while duration_s is None or world.now < duration_s:
            target = (time.monotonic() - start) * speed
            while world.now < target:
                run_once(base, hardware, link, world.now)
                world.step(step_s)
                hands.step()
                for detection in world.take_detections():
                    if camera is not None:
                        camera.send(detection)
                while told < len(world.collisions):
                    c = world.collisions[told]
                    say(COLLISION_LINE.format(time_s=c.time_s, x=c.x, y=c.y, what=c.what.value))
                    told += 1
            time.sleep(max(0.0, start + world.now / speed - time.monotonic()))  # until the next step is due
    finally:
        if isinstance(base, SimavrBase):
            base.close()
    return world
