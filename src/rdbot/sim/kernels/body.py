"""The body state outside its motion, compiled: a fresh state, contact at a point, the gyro's first reading.

What changes as the world advances lives in the body `state` (`layout` names its slots); the
Python objects around it set its inputs when they change (`robot.Wheels` the wheel targets, the
charger the battery's draw) and read its outputs when asked. Its motion, fixed step or event span
alike, is `kernels.glide`'s; what lives here is what the World asks when it places the robot.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.geometry import nearest
from rdbot.sim.kernels.layout import (
    BIAS,
    GYRO_NOISE,
    HELD,
    LSB_PER_DPS,
    MIN_GAP,
    NO_CONTACT,
    RADIUS,
    RELEASE,
    STATE_SIZE,
    TOUCHING,
)

INT16_MIN, INT16_MAX = -32768, 32767


def new_state() -> np.ndarray:
    """A zeroed body state (MIN_GAP infinite: nothing seen yet)."""
    state = np.zeros(STATE_SIZE)
    state[MIN_GAP] = math.inf
    return state


@numba.njit(cache=True)
def track(state: np.ndarray, scene: tuple, people: np.ndarray, x: float, y: float) -> int:
    """Record the gap at (x, y); the kind (layout.WALL...) of a contact beginning there, HELD or NO_CONTACT.

    A contact (the body's disc touching something) holds the body where it was: the caller does
    not move it. The episode ends once the gap opens beyond RELEASE.
    """
    gap, kind, _ = nearest(scene, people, x, y)
    gap -= state[RADIUS]
    if gap < state[MIN_GAP]:
        state[MIN_GAP] = max(gap, 0.0)
    if gap <= 0.0:
        if state[TOUCHING] == 0.0:
            state[TOUCHING] = 1.0
            return kind
        return HELD
    if gap > state[RELEASE]:
        state[TOUCHING] = 0.0
    return NO_CONTACT


@numba.njit(cache=True)
def gyro_reading(state: np.ndarray, noise_draw: float) -> int:
    """The gyro Z's raw int16 reading of a body at rest, its white noise scaled from the standard-normal
    `noise_draw` (the world's first reading; `glide` reads the gyro over every span after)."""
    dps = state[BIAS] + state[GYRO_NOISE] * noise_draw
    return min(INT16_MAX, max(INT16_MIN, round(dps * state[LSB_PER_DPS])))
