"""Simulator benchmark: simulated seconds per wall second for the base controller + world on floor-f.

Run: `python bench/sim.py [--seconds 120] [--people 6] [--seed 1] [--repeat 5]`.
Prints, measured in the same run on one core (nothing here is parallel), as simulated seconds per
CPU second of this process (process_time), the best of `--repeat` runs, so other load on a shared
machine counts as little as it can:
- base + world + byte link (the real BaseController over the in-memory UART, six pedestrians,
  rangers at 20 Hz, camera at 4 Hz) at 5 ms and 10 ms steps, the issue's target being 500x;
- the world alone (no base, no link), and the base controller alone (fixed readings);
- ultrasonic rays per second: ours (sphere tracing over the cached distance field, compiled)
  against a naive per-pixel march of the fine raster in Python, and the same march compiled;
- the distance field's build time against scipy.ndimage.distance_transform_edt on the same grid;
then a cProfile top-10 of the base + world loop, to say where the time goes.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import pstats
import time

import numba
import numpy as np
from scipy.ndimage import distance_transform_edt

import baseline
from rdbot.base.controller import BaseController
from rdbot.base.hal import Readings, WheelDrive
from rdbot.geometry import Pose
from rdbot.sim.drive import drive_base, parse_script
from rdbot.sim.kernels.edt import distance_transform
from rdbot.sim.site import world_from_site
from rdbot.sim.world import World
from rdbot.sites import demo_site

START = Pose(15.2, 8.0, math.pi / 2)  # the long east corridor, heading south
SCRIPT = "0:FWD 0, 40:RIGHT 180, 46:FWD 0, 90:LEFT 180, 96:FWD 0"


def _world(people: int, seed: int) -> World:
    return world_from_site(demo_site(), seed=seed, people=people, start=START)


def base_and_world(seconds: float, people: int, seed: int, step_s: float) -> float:
    """Simulated seconds per wall second of `drive_base` (base + world + link)."""
    world = _world(people, seed)
    began = time.process_time()
    run = drive_base(world, BaseController(), parse_script(SCRIPT), seconds, step_s=step_s)
    return run.end_s / (time.process_time() - began)


def world_alone(seconds: float, people: int, seed: int, step_s: float) -> float:
    """Simulated seconds per wall second of `World.step` with the wheels held at cruise."""
    world = _world(people, seed)
    world.drive(WheelDrive(180), WheelDrive(180))
    steps = round(seconds / step_s)
    began = time.process_time()
    for _ in range(steps):
        world.step(step_s)
    return steps * step_s / (time.process_time() - began)


def base_alone(seconds: float, step_s: float) -> float:
    """Simulated seconds per wall second of `BaseController.tick` on fixed readings."""
    controller = BaseController()
    readings = Readings(60, 62, 200, 200, 12, False, 90)
    steps = round(seconds / step_s)
    began = time.process_time()
    for k in range(steps):
        controller.tick(k * step_s, b"", readings)
    return steps * step_s / (time.process_time() - began)


def _march_python(walls: np.ndarray, mpp: float, x: float, y: float, angle: float, max_range: float) -> float:
    step = mpp
    dx, dy = math.cos(angle) * step, math.sin(angle) * step
    for k in range(int(max_range / step)):
        row, col = int((y + k * dy) / mpp), int((x + k * dx) / mpp)
        if not (0 <= row < walls.shape[0] and 0 <= col < walls.shape[1]) or walls[row, col]:
            return k * step
    return max_range


_march_compiled = numba.njit(cache=True)(_march_python)


def rays_per_second(seed: int) -> dict[str, float]:
    """Rays of 2 m from random free points, each method on the same rays."""
    site = demo_site()
    walls, mpp = site.walls(), site.meters_per_pixel
    world = _world(0, seed)
    floor = world.floor
    rng = np.random.default_rng(seed)
    points = []
    while len(points) < 2000:
        x, y = rng.uniform(0, floor.width_m), rng.uniform(0, floor.height_m)
        if floor.wall_distance(x, y) > 0.25:
            points.append((x, y, rng.uniform(-math.pi, math.pi)))
    xs, ys, angles = (np.array(v) for v in zip(*points, strict=True))
    out = np.empty(len(points))
    floor.cast_many(xs, ys, angles, 2.0, out=out)  # warm
    _march_compiled(walls, mpp, 1.0, 1.0, 0.0, 2.0)
    figures = {}
    began = time.process_time()
    for _ in range(20):
        floor.cast_many(xs, ys, angles, 2.0, out=out)
    elapsed = time.process_time() - began
    figures["rdbot sphere tracing (compiled, distance field)"] = 20 * len(points) / elapsed
    began = time.process_time()
    for x, y, a in points[:200]:
        _march_python(walls, mpp, x, y, a, 2.0)
    figures["naive per-pixel march (Python)"] = 200 / (time.process_time() - began)
    began = time.process_time()
    for _ in range(5):
        for x, y, a in points:
            _march_compiled(walls, mpp, x, y, a, 2.0)
    figures["naive per-pixel march (numba)"] = 5 * len(points) / (time.process_time() - began)
    return figures


def field_build() -> dict[str, float]:
    """Seconds to build the distance transform of floor-f's 2 cm grid, ours and scipy's."""
    site = demo_site()
    walls, mpp = site.walls(), site.meters_per_pixel
    pixels = max(1, round(0.02 / mpp))
    rows, cols = -(-walls.shape[0] // pixels), -(-walls.shape[1] // pixels)
    padded = np.zeros((rows * pixels, cols * pixels), dtype=bool)
    padded[: walls.shape[0], : walls.shape[1]] = walls
    blocked = np.pad(padded.reshape(rows, pixels, cols, pixels).any(axis=(1, 3)), 1, constant_values=True)
    distance_transform(blocked[:8, :8])  # compile
    began = time.process_time()
    ours = distance_transform(blocked)
    name = f"rdbot.sim.kernels.edt ({blocked.shape[0]} x {blocked.shape[1]} cells)"
    figures = {name: time.process_time() - began}
    began = time.process_time()
    theirs = distance_transform_edt(~blocked)
    figures["scipy.ndimage.distance_transform_edt"] = time.process_time() - began
    assert np.allclose(ours, theirs), "the two transforms disagree"
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="simulated seconds per run")
    parser.add_argument("--people", type=int, default=6)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=5, help="runs of each, the best one counts")
    args = parser.parse_args()
    base_and_world(30.0, args.people, args.seed, 0.005)  # compiled code loaded, the walkers' planner warmed
    print(f"floor-f, {args.people} pedestrians, rangers 20 Hz, camera 4 Hz, {args.seconds:.0f} s per run, "
          f"best of {args.repeat}")
    print("simulated seconds per CPU second of this process (target: 500x for base + world):")
    for step_s in (0.005, 0.010):
        rows = {
            "base + world + link": (base_and_world, args.seconds, args.people, args.seed, step_s),
            "world alone": (world_alone, args.seconds, args.people, args.seed, step_s),
            "base controller alone": (base_alone, args.seconds, step_s),
        }
        for name, (run, *run_args) in rows.items():
            rate = max(run(*run_args) for _ in range(args.repeat))  # other load only ever slows a run
            print(f"  step {step_s * 1000:.0f} ms  {name:<24} {rate:8.0f}x")
    print("ultrasonic rays (2 m) per second:")
    for name, rate in rays_per_second(args.seed).items():
        print(f"  {name:<48} {rate:12,.0f}")
    print("distance field build, seconds:")
    for name, seconds in field_build().items():
        print(f"  {name:<48} {seconds:8.3f}")
    profile = cProfile.Profile()
    world = _world(args.people, args.seed)  # built outside the profile
    profile.enable()
    drive_base(world, BaseController(), parse_script(SCRIPT), 30.0)
    profile.disable()
    stats = pstats.Stats(profile)
    areas: dict[str, float] = {}
    for (path, _, _), (_, _, own, _, _) in stats.stats.items():  # type: ignore[attr-defined]
        area = next((f"rdbot.{part}" for part in ("sim", "base", "protocol") if f"rdbot/{part}/" in path),
                    "other (numpy, builtins)")
        areas[area] = areas.get(area, 0.0) + own
    total = sum(areas.values())
    print("cProfile of base + world + link, 30 s simulated at 5 ms: own time by area")
    for area, own in sorted(areas.items(), key=lambda item: -item[1]):
        print(f"  {area:<28} {100 * own / total:5.1f} %")
    text = io.StringIO()
    pstats.Stats(profile, stream=text).sort_stats("tottime").print_stats(10)
    lines = [line for line in text.getvalue().splitlines() if line.strip()]
    print("top 10 functions by own time:")
    print("\n".join(lines[lines.index(next(x for x in lines if x.strip().startswith("ncalls"))):]))

if __name__ == "__main__":
    baseline.main_or_compare(main)
