"""The crowd's routine thinking, compiled: everyone busy with nothing new to decide, at once.

`scenery.people.Crowd.think` asks `routine` first. For each person (a row of `walkers`, of
`minds`, `layout.MIND_ACTIVITY`..., and of `routes`, the corners of their way) it either settles
what they want now and writes it into the walker's WANT_X, WANT_Y, or, leaving their row
untouched, marks them in `flags` for the crowd's Python rules: anyone whose wait, pause or block
is over, who reached the end of their way, or who has made no headway for 3 s, and, within
`notice_m` of the robot, anyone blocking it, bent on blocking it, or meeting it for the first
time (ahead of it, their choice to yield or block not yet drawn). What it settles is what those
rules give in the routine case (walk on past the corners reached toward the next at one's own
pace, stand, wait), near the robot kept clear of it by `foresight.choose` as the rules do: the
rules draw no random number there, so the draws come in the same order as if everyone went
through them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.foresight import choose
from rdbot.sim.kernels.layout import (
    A_BLOCKING,
    A_STANDING,
    A_WALKING,
    DISC_X,
    DISC_Y,
    MIND_ACTIVITY,
    MIND_ENCOUNTER,
    MIND_LAST_X,
    MIND_LAST_Y,
    MIND_LEG,
    MIND_LEGS,
    MIND_SCRIPTED,
    MIND_SPEED,
    MIND_STUCK_SINCE,
    MIND_UNTIL,
    VX,
    VY,
    WANT_X,
    WANT_Y,
)

HEADWAY_M = 0.2  # moving this far counts as headway
STUCK_S = 3.0  # a wanderer without headway this long picks another place


@numba.njit(cache=True)
def routine(walkers: np.ndarray, minds: np.ndarray, routes: np.ndarray, robot: tuple, now: float,
            waypoint_m: float, notice_m: float, side_mps: float, manner: np.ndarray, scene: tuple,
            flags: np.ndarray) -> int:
    """Settle every routine person's wanted velocity; flag the others (see the module). How many flagged.

    `robot` is (x, y, cos θ, sin θ, vx, vy): where it is, its heading, and the velocity people expect
    of it (`Crowd.think`); `side_mps` the least pace of someone getting out of its way; `manner` and
    `scene` as `foresight.choose` takes them.
    """
    robot_x, robot_y, hx, hy, robot_vx, robot_vy = robot
    flagged = 0
    for k in range(walkers.shape[0]):
        x, y = walkers[k, DISC_X], walkers[k, DISC_Y]
        activity = minds[k, MIND_ACTIVITY]
        want_x = want_y = 0.0
        headway = False
        special = False
        leg = int(minds[k, MIND_LEG])
        if activity == A_WALKING:
            tx = ty = dist = 0.0
            while leg < minds[k, MIND_LEGS]:  # past the corners they have reached, as the rules go
                tx, ty = routes[k, leg, 0], routes[k, leg, 1]
                dist = math.hypot(tx - x, ty - y)
                if dist > waypoint_m:
                    break
                leg += 1
            if leg >= minds[k, MIND_LEGS]:  # at the end of their way: the rules pause them (a draw) or stand
                special = True
            else:
                headway = math.hypot(x - minds[k, MIND_LAST_X], y - minds[k, MIND_LAST_Y]) > HEADWAY_M
                stuck = now - minds[k, MIND_STUCK_SINCE] > STUCK_S
                if not headway and stuck and minds[k, MIND_SCRIPTED] == 0.0:
                    special = True
                want_x = minds[k, MIND_SPEED] * (tx - x) / dist
                want_y = minds[k, MIND_SPEED] * (ty - y) / dist
        elif activity != A_STANDING and now >= minds[k, MIND_UNTIL]:
            special = True
        near = math.hypot(x - robot_x, y - robot_y) <= notice_m
        if near and not special:
            encounter = minds[k, MIND_ENCOUNTER]
            ahead = (x - robot_x) * hx + (y - robot_y) * hy
            special = activity == A_BLOCKING or encounter == 0.0 or (encounter < 0.0 and ahead > 0.0)
        if special:
            flags[k] = True
            flagged += 1
            continue
        flags[k] = False
        minds[k, MIND_LEG] = leg
        if headway:
            minds[k, MIND_LAST_X], minds[k, MIND_LAST_Y], minds[k, MIND_STUCK_SINCE] = x, y, now
        if near:  # yielding, or behind it: their way, or the way out nearest it
            pace = max(minds[k, MIND_SPEED], side_mps)
            want_x, want_y = choose((x, y, walkers[k, VX], walkers[k, VY]), (want_x, want_y), pace,
                                    (robot_x, robot_y, robot_vx, robot_vy), manner, scene)
        else:
            minds[k, MIND_ENCOUNTER] = -1.0
        walkers[k, WANT_X], walkers[k, WANT_Y] = want_x, want_y
    return flagged
