"""The ultrasonic rangers, compiled: each traces its cone of rays from the rim and reads the nearest echo.

`read` takes the floor's `scene` and `raster`, the `people`, the robot's `pose` (x, y, θ), the
`rig` (mounts, spread, dead, echo): each ranger's angle from the heading, the cone's ray angles
from its axis, the rangers that never answer, and the `echo` figures (`layout.E_RIM`...); and the
reading's `draws` (uniforms, u_at, normals, n_at): per ranger a uniform for its dropout and a
standard normal for its noise.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.geometry import trace
from rdbot.sim.kernels.layout import (
    E_DROPOUT,
    E_MAX_CM,
    E_MAX_M,
    E_MIN_CM,
    E_NOISE_CM,
    E_NOISE_FRACTION,
    E_RIM,
)


@numba.njit(cache=True)
def read(
    scene: tuple, raster: tuple, people: np.ndarray, pose: tuple, rig: tuple, draws: tuple
) -> tuple[int, int, int, int]:
    """The four readings, whole cm: the nearest hit over each cone, with noise and dropouts; no echo
    (nothing within the farthest echo, a dropout, a dead ranger) reads as echo[E_MAX_CM]."""
    x, y, theta = pose
    mounts, spread, dead, echo = rig
    uniforms, u_at, normals, n_at = draws
    rim, max_m = echo[E_RIM], echo[E_MAX_M]
    min_cm, max_cm = int(echo[E_MIN_CM]), int(echo[E_MAX_CM])
    out = [0, 0, 0, 0]
    for i in range(4):
        direction = theta + mounts[i]
        ox = x + rim * math.cos(direction)
        oy = y + rim * math.sin(direction)
        distance = max_m
        for j in range(spread.shape[0]):  # each ray only as far as the nearest hit so far: only nearer counts
            distance = min(distance, trace(scene, raster, people, ox, oy, direction + spread[j], distance))
        dropped = uniforms[u_at + i] < echo[E_DROPOUT]
        sigma = echo[E_NOISE_CM] + echo[E_NOISE_FRACTION] * distance * 100.0
        noisy = distance * 100.0 + sigma * normals[n_at + i]
        if dead[i] or dropped or distance >= max_m or noisy >= max_cm:
            out[i] = max_cm
        else:
            out[i] = max(min_cm, round(noisy))
    return out[0], out[1], out[2], out[3]
