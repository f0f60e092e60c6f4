"""A pedestrian's foresight, compiled: the least gap to the robot over the coming seconds, and the way out.

`scenery.people.Crowd` decides who minds the robot; `choose` does the arithmetic it asks ten times
a second of everyone near it: it foresees the person's own way (`gap_ahead`) and, if that comes
too close, `give_way` tries 35 others and keeps the one nearest it that stays clear. The person
comes as a tuple `walker` (x, y, vx, vy), the robot as `robot` (x, y, vx, vy), velocities as
(vx, vy) tuples, and the crowd's figures as the `manner` array (`layout.M_ACCEL`...).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.geometry import clearance
from rdbot.sim.kernels.layout import M_ACCEL, M_PERSONAL, M_REACH, M_ROOM, M_TOUCH

LOOK_AHEAD = (0.125, 0.25, 0.5, 0.75, 1.0)  # shares of the foresight horizon at which the gap is checked


@numba.njit(cache=True)
def gap_ahead(walker: tuple, want: tuple, robot: tuple, manner: np.ndarray) -> float:
    """The least gap to the robot's body over the next manner[M_REACH] s: the person going from their
    velocity to `want` at their bounded acceleration, the robot keeping its velocity."""
    x, y, vx, vy = walker
    ux, uy = want
    rx, ry, rvx, rvy = robot
    accel, reach_s = manner[M_ACCEL], manner[M_REACH]
    change = math.hypot(ux - vx, uy - vy)
    settle = change / accel  # seconds until the person walks at (ux, uy)
    half_a = 0.5 * accel / change if change > 0 else 0.0
    gap = math.inf
    for share in LOOK_AHEAD:
        t = share * reach_s
        speeding = min(t, settle)
        px = x + vx * speeding + half_a * (ux - vx) * speeding * speeding + ux * (t - speeding)
        py = y + vy * speeding + half_a * (uy - vy) * speeding * speeding + uy * (t - speeding)
        gap = min(gap, math.hypot(px - rx - rvx * t, py - ry - rvy * t))
    return gap - manner[M_TOUCH]


@numba.njit(cache=True)
def give_way(walker: tuple, walk: tuple, heading: float, pace: float, robot: tuple, manner: np.ndarray,
             scene: tuple) -> tuple[float, float]:
    """The velocity nearest the person's own way (`heading`) that keeps manner[M_PERSONAL] clear of the
    robot, else the one that keeps farthest from it, among: their `walk`, half of it, standing still;
    at `pace` and half of it, twelve directions around `heading` and the four of the robot's way.
    A velocity that would bring a wall or an obstacle within manner[M_ROOM] of the person in 0.3 s is
    not taken (standing still always may be)."""
    x, y = walker[0], walker[1]
    wx, wy = walk
    rvx, rvy = robot[2], robot[3]
    robot_heading = math.atan2(rvy, rvx)
    best_x, best_y, best_score = 0.0, 0.0, -math.inf
    cos_h, sin_h = math.cos(heading), math.sin(heading)
    for k in range(35):
        if k == 0:
            ux, uy = wx, wy
        elif k == 1:
            ux, uy = 0.5 * wx, 0.5 * wy
        elif k == 2:
            ux, uy = 0.0, 0.0
        else:
            j = (k - 3) // 2
            angle = heading + j * math.pi / 6 if j < 12 else robot_heading + (j - 12) * math.pi / 2
            speed = pace if (k - 3) % 2 == 0 else 0.5 * pace
            ux, uy = speed * math.cos(angle), speed * math.sin(angle)
        gap = gap_ahead(walker, (ux, uy), robot, manner)
        along = (ux * cos_h + uy * sin_h) / pace  # -1 .. 1: how much its own way
        score = 10.0 + along if gap >= manner[M_PERSONAL] else gap  # any safe choice beats every unsafe one
        if score <= best_score:
            continue
        if (ux != 0.0 or uy != 0.0) and clearance(scene, x + 0.3 * ux, y + 0.3 * uy) < manner[M_ROOM]:
            continue  # a wall or an obstacle that way
        best_x, best_y, best_score = ux, uy, score
    return best_x, best_y


@numba.njit(cache=True)
def choose(walker: tuple, walk: tuple, pace: float, robot: tuple, manner: np.ndarray,
           scene: tuple) -> tuple[float, float]:
    """The person's `walk` if it keeps manner[M_PERSONAL] clear of the robot over the horizon, else
    `give_way`'s choice at `pace`: toward their way, or, standing, sideways out of the robot's path."""
    if gap_ahead(walker, walk, robot, manner) >= manner[M_PERSONAL]:
        return walk
    x, y = walker[0], walker[1]
    wx, wy = walk
    rx, ry, rvx, rvy = robot
    if wx or wy:
        heading = math.atan2(wy, wx)
    else:  # standing: their way is out of its path, sideways
        right = rvx * (y - ry) - rvy * (x - rx) >= 0
        heading = math.atan2(rvy, rvx) + (math.pi / 2 if right else -math.pi / 2)
    return give_way(walker, walk, heading, pace, robot, manner, scene)
