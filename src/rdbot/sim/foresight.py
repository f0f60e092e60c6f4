"""A pedestrian's foresight, compiled: the least gap to the robot over the coming seconds, and the way out.

`people.Crowd` decides who minds the robot; these two functions do the arithmetic it asks ten
times a second of everyone near it: `gap_ahead` foresees one velocity, `give_way` tries 35 and
keeps the one nearest the person's own way that stays clear (see `people.Crowd._around_robot`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim import raycast

LOOK_AHEAD = (0.125, 0.25, 0.5, 0.75, 1.0)  # shares of the foresight horizon at which the gap is checked


@numba.njit(cache=True)
def gap_ahead(
    x: float, y: float, vx: float, vy: float, ux: float, uy: float,
    rx: float, ry: float, rvx: float, rvy: float, accel: float, reach_s: float, touch_m: float,
) -> float:
    """The least gap to the robot's body over the next `reach_s`: the person at (x, y) going from
    velocity (vx, vy) to (ux, uy) at their bounded acceleration, the robot at (rx, ry) keeping its
    velocity (rvx, rvy); `touch_m` is the distance between their centres when they touch."""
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
    return gap - touch_m


@numba.njit(cache=True)
def give_way(
    x: float, y: float, vx: float, vy: float, wx: float, wy: float, heading: float, pace: float,
    rx: float, ry: float, rvx: float, rvy: float, accel: float, reach_s: float, touch_m: float,
    personal_m: float, room_m: float, field: np.ndarray, cell: float, discs: np.ndarray, boxes: np.ndarray,
) -> tuple[float, float]:
    """The velocity nearest the person's own way (`heading`) that keeps `personal_m` clear of the robot,
    else the one that keeps farthest from it, among: their walk (wx, wy), half of it, standing still;
    at `pace` and half of it, twelve directions around `heading` and the four of the robot's way.
    A velocity that would bring a wall or an obstacle within `room_m` of the person in 0.3 s is not
    taken (standing still always may be)."""
    no_people = np.zeros((0, 3))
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
        gap = gap_ahead(x, y, vx, vy, ux, uy, rx, ry, rvx, rvy, accel, reach_s, touch_m)
        along = (ux * cos_h + uy * sin_h) / pace  # -1 .. 1: how much its own way
        score = 10.0 + along if gap >= personal_m else gap  # any safe choice beats every unsafe one
        if score <= best_score:
            continue
        if (ux != 0.0 or uy != 0.0) and raycast.nearest(
            field, cell, x + 0.3 * ux, y + 0.3 * uy, discs, boxes, no_people
        )[0] < room_m:
            continue  # a wall or an obstacle that way
        best_x, best_y, best_score = ux, uy, score
    return best_x, best_y
