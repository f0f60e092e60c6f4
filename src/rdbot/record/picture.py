"""The brain's picture and the simulation's truth as Foxglove's well-known messages (no I/O).

Frames: `map` is the site's frame in metres (x along the plan's columns, y along its rows, so
row 0 of the plan is y = 0; θ turns x towards y), `base_link` the robot's body (x forward).
Every function takes values and a timestamp and returns a message, for `Recorder` to log.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from foxglove import messages as fm

MAP = "map"
BASE = "base_link"
CAMERA = "camera"  # the phone's lens, looking forward: x right, y down, z forward (the optical frame)
SONAR_ORDER = ("front", "right", "back", "left")  # LaserScan beams, 90° apart from the heading
NO_ECHO_CM = 200  # what a ranger reads with nothing in reach

_RED = fm.Color(r=0.9, g=0.15, b=0.1, a=0.9)
_BLUE = fm.Color(r=0.1, g=0.4, b=0.95, a=0.35)
_GREEN = fm.Color(r=0.1, g=0.7, b=0.2, a=0.9)
_ORANGE = fm.Color(r=1.0, g=0.55, b=0.0, a=0.9)
_GREY = fm.Color(r=0.45, g=0.45, b=0.45, a=0.9)
_WHITE = fm.Color(r=1.0, g=1.0, b=1.0, a=1.0)
_OPTICAL = fm.Quaternion(x=-0.5, y=0.5, z=-0.5, w=0.5)  # base_link (x forward, z up) → the optical frame


def stamp(ns: int) -> fm.Timestamp:
    """A Foxglove timestamp from nanoseconds."""
    return fm.Timestamp(ns // 1_000_000_000, ns % 1_000_000_000)


def _quat(theta: float) -> fm.Quaternion:
    return fm.Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))


def pose(x: float, y: float, theta: float, z: float = 0.0) -> fm.Pose:
    """A planar pose as a Foxglove pose."""
    return fm.Pose(position=fm.Vector3(x=x, y=y, z=z), orientation=_quat(theta))


def transform(ns: int, x: float, y: float, theta: float, lens_m: float | None = None) -> fm.FrameTransforms:
    """map → base_link at the brain's estimate; with `lens_m`, base_link → camera too (a lens that high)."""
    tf = fm.FrameTransform(timestamp=stamp(ns), parent_frame_id=MAP, child_frame_id=BASE,
                           translation=fm.Vector3(x=x, y=y, z=0.0), rotation=_quat(theta))
    if lens_m is None:
        return fm.FrameTransforms(transforms=[tf])
    lens = fm.FrameTransform(timestamp=stamp(ns), parent_frame_id=BASE, child_frame_id=CAMERA,
                             translation=fm.Vector3(x=0.0, y=0.0, z=lens_m), rotation=_OPTICAL)
    return fm.FrameTransforms(transforms=[tf, lens])


def pose_in_frame(ns: int, x: float, y: float, theta: float) -> fm.PoseInFrame:
    """A pose in the map frame."""
    return fm.PoseInFrame(timestamp=stamp(ns), frame_id=MAP, pose=pose(x, y, theta))


def estimate(ns: int, snap: Mapping[str, Any]) -> fm.SceneUpdate:
    """The brain's estimate: an arrow at its pose and a disc of twice its 1-sigma position error."""
    theta = math.radians(float(snap["angle"]))
    x, y = float(snap["x"]), float(snap["y"])
    sigma2 = max(2.0 * float(snap["uncertainty_m"]), 0.01)
    entity = fm.SceneEntity(
        timestamp=stamp(ns), frame_id=MAP, id="estimate",
        arrows=[fm.ArrowPrimitive(pose=pose(x, y, theta, 0.05), shaft_length=0.3, shaft_diameter=0.05,
                                  head_length=0.12, head_diameter=0.12, color=_BLUE)],
        cylinders=[fm.CylinderPrimitive(pose=pose(x, y, 0.0, 0.01), bottom_scale=1.0, top_scale=1.0,
                                        size=fm.Vector3(x=2 * sigma2, y=2 * sigma2, z=0.02), color=_BLUE)],
        texts=[fm.TextPrimitive(pose=pose(x, y, 0.0, 0.5), billboard=True, font_size=12.0,
                                scale_invariant=True, color=_WHITE,
                                text=f"{snap['state']}  ±{sigma2:.2f} m")],
    )
    return fm.SceneUpdate(entities=[entity])


def path(ns: int, points: Sequence[Sequence[float]]) -> fm.PosesInFrame:
    """The planned path, each waypoint facing the next."""
    poses = []
    for i, (x, y) in enumerate(points):
        nx, ny = points[min(i + 1, len(points) - 1)]
        heading = math.atan2(ny - y, nx - x) if (nx, ny) != (x, y) else 0.0
        poses.append(pose(float(x), float(y), heading))
    return fm.PosesInFrame(timestamp=stamp(ns), frame_id=MAP, poses=poses)


def ranges(ns: int, sensors: Mapping[str, Any]) -> fm.LaserScan:
    """The four rangers as a four-beam scan in base_link (no echo: an infinite range)."""
    beams = []
    for name in SONAR_ORDER:
        cm = sensors.get(name)
        beams.append(math.inf if cm is None or cm >= NO_ECHO_CM else float(cm) / 100.0)
    return fm.LaserScan(timestamp=stamp(ns), frame_id=BASE, pose=pose(0.0, 0.0, 0.0),
                        start_angle=0.0, end_angle=1.5 * math.pi, ranges=beams)


def grid(ns: int, cells: np.ndarray, cell_m: float) -> fm.Grid:
    """A boolean raster (row 0 at y = 0) as an occupancy grid: 100 where True, 0 elsewhere."""
    cols = cells.shape[1]
    data = (np.asarray(cells, dtype=np.uint8) * 100).tobytes()
    return fm.Grid(
        timestamp=stamp(ns), frame_id=MAP, pose=pose(0.0, 0.0, 0.0), column_count=cols,
        cell_size=fm.Vector2(x=cell_m, y=cell_m), row_stride=cols, cell_stride=1,
        fields=[fm.PackedElementField(name="occupancy", offset=0,
                                      type=fm.PackedElementFieldNumericType.Uint8)],
        data=data,
    )


def markers(ns: int, registry: Iterable[tuple[int, float, float, float, str]],
            seen: Iterable[int] = ()) -> fm.SceneUpdate:
    """The site's markers (id, x, y, facing, label): small plates, the ones just `seen` in green."""
    seen = set(seen)
    entities = []
    for marker_id, x, y, facing, label in registry:
        color = _GREEN if marker_id in seen else _GREY
        entities.append(fm.SceneEntity(
            timestamp=stamp(ns), frame_id=MAP, id=f"marker-{marker_id}",
            cubes=[fm.CubePrimitive(pose=pose(x, y, facing, 0.3), size=fm.Vector3(x=0.03, y=0.25, z=0.25),
                                    color=color)],
            texts=[fm.TextPrimitive(pose=pose(x, y, 0.0, 0.6), billboard=True, font_size=11.0,
                                    scale_invariant=True, color=_WHITE, text=f"{marker_id} {label}".strip())],
        ))
    return fm.SceneUpdate(entities=entities)


def truth(ns: int, x: float, y: float, theta: float, people: Iterable[tuple[float, float, float]],
          trolleys: Iterable[tuple[float, float, float, float, float]],
          robot_radius_m: float) -> fm.SceneUpdate:
    """The simulation's truth: the robot's disc and heading, people (x, y, radius), trolleys (boxes)."""
    robot = fm.SceneEntity(
        timestamp=stamp(ns), frame_id=MAP, id="truth-robot",
        cylinders=[fm.CylinderPrimitive(pose=pose(x, y, 0.0, 0.15), bottom_scale=1.0, top_scale=1.0,
                                        size=fm.Vector3(x=2 * robot_radius_m, y=2 * robot_radius_m, z=0.3),
                                        color=_ORANGE)],
        arrows=[fm.ArrowPrimitive(pose=pose(x, y, theta, 0.32), shaft_length=0.25, shaft_diameter=0.04,
                                  head_length=0.1, head_diameter=0.1, color=_ORANGE)],
    )
    crowd = fm.SceneEntity(
        timestamp=stamp(ns), frame_id=MAP, id="truth-people",
        cylinders=[fm.CylinderPrimitive(pose=pose(px, py, 0.0, 0.85), bottom_scale=1.0, top_scale=1.0,
                                        size=fm.Vector3(x=2 * r, y=2 * r, z=1.7), color=_RED)
                   for px, py, r in people],
    )
    boxes = fm.SceneEntity(
        timestamp=stamp(ns), frame_id=MAP, id="truth-trolleys",
        cubes=[fm.CubePrimitive(pose=pose(bx, by, bt, 0.45), size=fm.Vector3(x=length, y=width, z=0.9),
                                color=_GREY)
               for bx, by, length, width, bt in trolleys],
    )
    return fm.SceneUpdate(entities=[robot, crowd, boxes])


def log(ns: int, level: str, name: str, text: str) -> fm.Log:
    """A line for Foxglove's Log panel; `level` is debug, info, warning or error."""
    levels = {"debug": fm.LogLevel.Debug, "info": fm.LogLevel.Info, "warning": fm.LogLevel.Warning,
              "error": fm.LogLevel.Error}
    return fm.Log(timestamp=stamp(ns), level=levels[level], message=text, name=name)
