"""The odometry scale: true metres per metre the base reports, learnt from marker fixes after straight drives.

The base has no encoders: it reports the distance its PWM should have driven, and each robot's
wheels differ from that by a few %. A drive from one fix to the next shows the scale: where the fix
says the robot is, against where the odometry alone put it. One sighting says that only roughly: a
first sighting of a marker is often a far one (2-3 m), some 10 cm off along the drive, which is 2 %
of a 5 m drive, as much as the scale is to learn. So a drive is not judged by the fix that ends it
but by where the fixes that follow settle: the lesson stays open while the robot passes the marker,
each further measured fix of the pass moves the judged point (the estimate after it, its error smaller with
each sighting), and the lesson is taught when the pass ends: the robot has driven `scale_pass_m`
past its last fix (`end_pass`), or the next drive that can teach ends in a fix. (Seed 5150's runs of
tests/run/test_run_noisy_line.py: the first sightings of a pass, 2-2.5 m off, put the drive's scale
at 0.997; the pass settled 10 cm further on, at the 1.015 the wheels truly had, and with 0.997 the
next 20-35 m without a marker ended 0.36-0.7 m short.)

The lesson, the scale the drive shows, is weighed against the scale learnt so far by their
variances (a scalar Kalman update): its error is that of the estimate where the drive began, of the
judged point, the wheels' slip, any guessed distance, and the heading's error over the part of the
drive that was not straight, all over the drive's length. A lesson further off than `scale_gate`
sigmas (a bump, a wrong wall match) is not taught at all. Only mostly straight drives teach (the
displacement at least 80 % of the distance driven).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

_STRAIGHT = 0.8  # a drive whose displacement is at least this share of its distance is straight


class ScaleConfig(Protocol):
    """The `LocaliserConfig` fields the scale reads."""

    scale_sigma: float
    scale_sigma_floor: float
    slip_m_per_sqrt_m: float
    scale_gate: float
    scale_min_travel_m: float
    scale_pass_m: float
    scale_bounds: tuple[float, float]


@dataclass(frozen=True, slots=True)
class Leg:
    """The odometry between two fixes, as the localiser kept it (metres, the scale applied)."""

    dx: float  # displacement
    dy: float
    travelled_m: float  # distance along the path
    guessed_m: float  # distance filled in by guess
    heading_m: float  # the heading's error times the part of the leg that was not straight


@dataclass(slots=True)
class _Lesson:
    """An open drive: where it began and the odometry since, and the point it is judged by."""

    x: float  # the estimate where the drive began
    y: float
    sigma_m: float  # its 1-sigma error
    scale: float  # the scale its odometry was taken with
    dx: float = 0.0  # the odometry since, summed over its legs
    dy: float = 0.0
    travelled_m: float = 0.0
    guessed_m: float = 0.0
    heading_m: float = 0.0
    judged: tuple[float, float, float, float, float, float] | None = None  # x, y, sigma, dx, dy, travelled

    def add(self, leg: Leg) -> None:
        self.dx += leg.dx
        self.dy += leg.dy
        self.travelled_m += leg.travelled_m
        self.guessed_m += leg.guessed_m
        self.heading_m = math.hypot(self.heading_m, leg.heading_m)


class OdometryScale:
    """The scale and its variance, and the drive whose lesson is still open."""

    __slots__ = ("_config", "_lesson", "_var", "judging", "scale")

    def __init__(self, config: ScaleConfig) -> None:
        self._config = config
        self.scale = 1.0
        self._var = config.scale_sigma**2
        self._lesson: _Lesson | None = None
        self.judging = False  # a drive's lesson waits for its pass to end (`end_pass`)

    def fixed(
        self, leg: Leg, start: tuple[float, float, float], after: tuple[float, float, float] | None,
    ) -> None:
        """A fix ended `leg`, which began at `start` (the estimate then: x, y, 1-sigma m). `after` is the
        estimate the fix made (x, y, 1-sigma m), or None for a fix that measures nothing (id only)."""
        c = self._config
        lesson, scale = self._lesson, self.scale
        if leg.travelled_m >= c.scale_min_travel_m:  # a new drive that can teach: the open one is judged
            self.end_pass()
            straight = math.hypot(leg.dx, leg.dy) >= _STRAIGHT * leg.travelled_m
            lesson = self._lesson = _Lesson(*start, scale) if straight else None
        if lesson is None:
            return
        lesson.add(leg)
        if after is not None:
            lesson.judged = (*after, lesson.dx, lesson.dy, lesson.travelled_m)
            self.judging = True

    def end_pass(self) -> None:
        """The fixes of the open drive's pass are over: its lesson is taught from the last of them."""
        lesson = self._lesson
        self._lesson = None
        self.judging = False
        if lesson is not None:
            self._teach(lesson)

    def _teach(self, lesson: _Lesson) -> None:
        if lesson.judged is None:
            return
        c = self._config
        x, y, sigma, dx, dy, travelled = lesson.judged
        straight = math.hypot(dx, dy)
        if straight < _STRAIGHT * travelled:
            return
        along = ((x - lesson.x - dx) * dx + (y - lesson.y - dy) * dy) / straight
        taught = lesson.scale * (1.0 + along / straight)
        noise_m = math.hypot(lesson.sigma_m, sigma, c.slip_m_per_sqrt_m * math.sqrt(travelled),
                             lesson.guessed_m, lesson.heading_m)
        taught_var = (self.scale * noise_m / straight) ** 2
        innovation = taught - self.scale
        if innovation**2 > c.scale_gate**2 * (self._var + taught_var):
            return
        gain = self._var / (self._var + taught_var)
        low, high = c.scale_bounds
        self.scale = max(low, min(high, self.scale + gain * innovation))
        self._var = max(c.scale_sigma_floor**2, (1.0 - gain) * self._var)
