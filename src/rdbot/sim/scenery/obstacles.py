"""Obstacles not on the map: round ones (`Disc`: a bin, a drip stand) and boxes (`Box`: a trolley).

    Floor(walls, mpp, obstacles=[Box(4.0, 10.0, 1.0, 0.6), Disc(7.0, 2.0, 0.25)])

They stand still; the floor's clearances, contacts and rays see them exactly (not through the
wall field), from the arrays `shape_arrays` makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rdbot.sim.kernels.layout import BOX_COLUMNS, DISC_COLUMNS


def finite_number(name: str, value: float) -> float:
    """`value` as a float; ValueError naming `name` unless it is a finite number."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def positive_metres(name: str, value: float) -> float:
    """`value` as a float; ValueError naming `name` unless it is a positive number of metres."""
    if finite_number(name, value) <= 0:
        raise ValueError(f"{name} must be a positive number of metres, got {value!r}")
    return float(value)


@dataclass(frozen=True, slots=True)
class Disc:
    """A round obstacle that is not on the map (a bin, a drip stand): centre and radius in metres."""

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        finite_number("Disc.x", self.x)
        finite_number("Disc.y", self.y)
        positive_metres("Disc.radius", self.radius)


@dataclass(frozen=True, slots=True)
class Box:
    """A rectangular obstacle that is not on the map (a trolley): centre, length along `theta`, width."""

    x: float
    y: float
    length: float
    width: float
    theta: float = 0.0

    def __post_init__(self) -> None:
        finite_number("Box.x", self.x)
        finite_number("Box.y", self.y)
        positive_metres("Box.length", self.length)
        positive_metres("Box.width", self.width)
        finite_number("Box.theta", self.theta)


Obstacle = Disc | Box


def shape_arrays(obstacles: tuple[Obstacle, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The obstacles as the kernels' disc and box arrays (`kernels.layout`'s columns)."""
    discs = [(o.x, o.y, o.radius) for o in obstacles if isinstance(o, Disc)]
    boxes = [(o.x, o.y, o.length / 2, o.width / 2, o.theta) for o in obstacles if isinstance(o, Box)]
    return (
        np.array(discs, dtype=np.float64).reshape(-1, DISC_COLUMNS),
        np.array(boxes, dtype=np.float64).reshape(-1, BOX_COLUMNS),
    )
