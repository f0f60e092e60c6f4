"""The walkers' step, compiled: each person moves toward the velocity they want, never into walls,
obstacles or the robot, and measures the floor only when what they know no longer proves a move free."""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.geometry import clearance
from rdbot.sim.kernels.layout import (
    ACCEL,
    DISC_R,
    DISC_X,
    DISC_Y,
    KEEP_OFF,
    ROOM,
    STEP,
    VX,
    VY,
    WANT_X,
    WANT_Y,
    X,
    Y,
)

_LIPSCHITZ = math.sqrt(2.0)  # the bilinear wall field changes at most this much per metre moved


@numba.njit(cache=True)
def walk(walkers: np.ndarray, scene: tuple, state: np.ndarray) -> None:
    """Move every walker (`layout`'s walker rows) one step of state[STEP] s toward their wanted
    velocity, never into the scene or the keep-off disc round the robot at state[X], state[Y].

    Velocity changes at most state[ACCEL] · dt per step (no teleporting); a blocked move tries sliding
    along x or y alone, and stops the walker if both are blocked. Walker k never comes closer than
    its KEEP_OFF to the robot, unless it is already that close and moving away. The scene is only
    measured when its ROOM, the clearance known less what the walker has moved since, no longer
    proves a move free: the same moves, without a field lookup on most steps; someone standing who
    wants to stand, their room known, is passed over (the step would leave them as they are).
    """
    dt = state[STEP]
    keep_x, keep_y = state[X], state[Y]
    limit = state[ACCEL] * dt
    for k in range(walkers.shape[0]):
        dvx = walkers[k, WANT_X] - walkers[k, VX]
        dvy = walkers[k, WANT_Y] - walkers[k, VY]
        if walkers[k, VX] == 0.0 and walkers[k, VY] == 0.0 and dvx == 0.0 and dvy == 0.0 and (
                walkers[k, ROOM] >= walkers[k, DISC_R]):
            continue  # standing, and staying: this step would change nothing of theirs
        if dvx != 0.0 or dvy != 0.0:  # at the pace they want (most steps): nothing to change
            dv = math.hypot(dvx, dvy)
            if dv > limit:
                dvx *= limit / dv
                dvy *= limit / dv
            walkers[k, VX] += dvx
            walkers[k, VY] += dvy
        x, y, radius = walkers[k, DISC_X], walkers[k, DISC_Y], walkers[k, DISC_R]
        keep_off = walkers[k, KEEP_OFF]
        moved = False
        for attempt in range(3):
            nx = x + walkers[k, VX] * dt if attempt != 2 else x
            ny = y + walkers[k, VY] * dt if attempt != 1 else y
            room = walkers[k, ROOM] - _LIPSCHITZ * math.hypot(nx - x, ny - y)
            if room < radius:  # not proved free: measure
                room = clearance(scene, nx, ny)
                if room < radius:
                    continue
            # hypot is never below either side: most people are too far for the keep-off disc to matter
            if abs(nx - keep_x) < keep_off and abs(ny - keep_y) < keep_off:
                gap = math.hypot(nx - keep_x, ny - keep_y)
                if gap < keep_off and gap <= math.hypot(x - keep_x, y - keep_y):
                    continue
            if attempt == 1:
                walkers[k, VY] = 0.0
            elif attempt == 2:
                walkers[k, VX] = 0.0
            walkers[k, DISC_X], walkers[k, DISC_Y] = nx, ny
            walkers[k, ROOM] = room
            moved = True
            break
        if not moved:
            walkers[k, VX] = 0.0
            walkers[k, VY] = 0.0
