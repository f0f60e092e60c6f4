"""A deployment's values: its markers, rooms, kitchen, map and per-part settings (`Site`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rdbot.geometry import Pose, wrap_angle
from rdbot.nav.grid import CoarseGrid

KITCHEN = "kitchen"
"""The place name of the site's kitchen marker (see `Site.place`)."""


def calibrated_pose(x: float, y: float, facing: float, reading_distance_m: float) -> Pose:
    """Where the robot stands to read a marker at (x, y) facing `facing`: in front of it, facing it."""
    return Pose(
        x + reading_distance_m * math.cos(facing),
        y + reading_distance_m * math.sin(facing),
        wrap_angle(facing + math.pi),
    )


class UnknownPlace(KeyError):
    """A place name that is no room, not "kitchen" and no marker id of the site."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True, slots=True)
class Marker:
    """An ArUco marker on a wall.

    - x, y: the marker's centre on the wall face, metres in the map frame;
    - facing: radians, the direction its face points, into the corridor (θ convention of SPEC §3);
    - pose: the calibrated robot pose (`calibrated_pose` unless the site file says otherwise).
    """

    id: int
    x: float
    y: float
    facing: float
    label: str
    pose: Pose


@dataclass(frozen=True, slots=True)
class Room:
    """A room staff can order to: arrival is confirmed by `marker_id` (or a second door's marker).

    `pin` is the patient's PIN: by default the last 4 digits of the name, zero-padded ("F-024" -> "0024").
    """

    name: str
    marker_id: int
    pin: str
    other_markers: tuple[int, ...] = ()

    @property
    def marker_ids(self) -> tuple[int, ...]:
        """Every marker at one of the room's doors, the main one first."""
        return (self.marker_id, *self.other_markers)


@dataclass(frozen=True, slots=True, eq=False)
class Site:
    """A validated site: build one with `rdbot.sites.load_site`, never by hand in production code.

    Sites compare and hash by identity: one object per loaded file, usable as a cache key.

    `map_path` is the map.bin; for a site described by a geometry file (`geometry_path`), it is
    the generated map in the cache. The loader reads it and hands the site its `wall_raster`
    (read-only) and the `coarse_grid` built from it: a Site never reads a file. The settings
    tables are the file's [base], [brain], [mission] and [sim] tables as parsed; each part
    validates its own keys.
    """

    name: str
    source: Path
    map_path: Path
    meters_per_pixel: float
    cell_size_m: float
    robot_radius_m: float
    reading_distance_m: float
    markers: dict[int, Marker]
    rooms: dict[str, Room]
    kitchen_marker: int
    home_markers: frozenset[int]
    wall_raster: np.ndarray
    coarse_grid: CoarseGrid
    base_settings: dict[str, Any] = field(default_factory=dict)
    brain_settings: dict[str, Any] = field(default_factory=dict)
    mission_settings: dict[str, Any] = field(default_factory=dict)
    sim_settings: dict[str, Any] = field(default_factory=dict)
    geometry_path: Path | None = None
    marker_side_m: float = 0.15  # the printed black square's side, metres

    def __post_init__(self) -> None:
        self.wall_raster.flags.writeable = False

    def walls(self) -> np.ndarray:
        """The fine wall raster (bool, True = wall, row 0 at the top), read-only."""
        return self.wall_raster

    def grid(self) -> CoarseGrid:
        """The coarse grid the planner uses."""
        return self.coarse_grid

    @property
    def width_m(self) -> float:
        """The plan's width in metres."""
        return self.walls().shape[1] * self.meters_per_pixel

    @property
    def height_m(self) -> float:
        """The plan's height in metres."""
        return self.walls().shape[0] * self.meters_per_pixel

    @property
    def room_markers(self) -> dict[str, tuple[int, ...]]:
        """Room name -> the markers that confirm arrival there, the main door first."""
        return {room.name: room.marker_ids for room in self.rooms.values()}

    def place(self, name: str) -> Marker:
        """The marker of a named place: a room name ("F-024"), "kitchen", or a marker id ("201").

        Raises UnknownPlace (a KeyError) naming the places this site knows.
        """
        if name.strip().lower() == KITCHEN:
            return self.markers[self.kitchen_marker]
        if name in self.rooms:
            return self.markers[self.rooms[name].marker_id]
        if name.strip().isdigit() and int(name) in self.markers:
            return self.markers[int(name)]
        rooms = ", ".join(sorted(self.rooms))
        raise UnknownPlace(
            f"no place {name!r} in site {self.name}: give a room ({rooms}), {KITCHEN!r}, or a marker id "
            f"({', '.join(map(str, sorted(self.markers)))})"
        )

