"""The crowd's routine thinking, compiled: everyone far from the robot and busy with nothing new, at once.

`scenery.people.Crowd.think` asks `routine` first. For each person (a row of `walkers` and of
`minds`, `layout.MIND_ACTIVITY`...) it either settles what they want now and writes it into the
walker's WANT_X, WANT_Y, or, leaving their row untouched, marks them in `flags` for the crowd's
Python rules: anyone within `notice_m` of the robot, anyone whose wait, pause or block is over,
who reached the corner they were heading for, or who has made no headway for 3 s. What it settles
is what those rules give in the routine case (walk on toward the corner at one's own pace, stand,
wait): the rules draw no random number there, so the draws come in the same order as if everyone
went through them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.layout import (
    A_STANDING,
    A_WALKING,
    DISC_X,
    DISC_Y,
    MIND_ACTIVITY,
    MIND_ENCOUNTER,
    MIND_LAST_X,
    MIND_LAST_Y,
    MIND_SCRIPTED,
    MIND_SPEED,
    MIND_STUCK_SINCE,
    MIND_TARGET_X,
    MIND_TARGET_Y,
    MIND_UNTIL,
    WANT_X,
    WANT_Y,
)

HEADWAY_M = 0.2  # moving this far counts as headway
STUCK_S = 3.0  # a wanderer without headway this long picks another place


@numba.njit(cache=True)
def routine(walkers: np.ndarray, minds: np.ndarray, robot_x: float, robot_y: float, now: float,
            waypoint_m: float, notice_m: float, flags: np.ndarray) -> int:
    """Settle every routine person's wanted velocity; flag the others (see the module). How many flagged."""
    flagged = 0
    for k in range(walkers.shape[0]):
        x, y = walkers[k, DISC_X], walkers[k, DISC_Y]
        activity = minds[k, MIND_ACTIVITY]
        want_x = want_y = 0.0
        headway = False
        special = False
        if activity == A_WALKING:
            tx, ty = minds[k, MIND_TARGET_X], minds[k, MIND_TARGET_Y]
            dist = math.hypot(tx - x, ty - y)
            if not dist > waypoint_m:  # at the corner (or none left: NaN)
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
        if special or math.hypot(x - robot_x, y - robot_y) <= notice_m:
            flags[k] = True
            flagged += 1
            continue
        flags[k] = False
        if headway:
            minds[k, MIND_LAST_X], minds[k, MIND_LAST_Y], minds[k, MIND_STUCK_SINCE] = x, y, now
        minds[k, MIND_ENCOUNTER] = -1.0
        walkers[k, WANT_X], walkers[k, WANT_Y] = want_x, want_y
    return flagged
