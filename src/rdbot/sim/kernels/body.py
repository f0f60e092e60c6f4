"""The World's per-step physics in one compiled call: wheels, body motion and contact, walkers, gyro, battery.

What changes every step lives in the body `state` (`layout` names its slots). The Python objects
around it set its inputs when they change (`robot.Wheels` the wheel targets, the charger the
battery's draw) and read its outputs when asked, so a 5 ms step makes a single call into compiled
code instead of a dozen small Python ones. The order of a step, and every formula, is the one
`robot.py` and `sensors.py` document: the wheels follow their targets through the motor lag and
slip, the body moves unless its disc would touch something (a contact: the wheels stall), the
walkers move toward the velocities the crowd chose, the gyro reads the turn, and the battery
spends the step's energy.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.geometry import nearest
from rdbot.sim.kernels.layout import (
    BIAS,
    BIAS_DRAW,
    BIAS_WALK,
    CAPACITY,
    CELL,
    DISTANCE,
    ENERGY,
    GYRO_DRAW,
    GYRO_NOISE,
    HELD,
    LEFT_LAG,
    LEFT_MPS,
    LEFT_TARGET,
    LSB_PER_DPS,
    MIN_GAP,
    NO_CONTACT,
    RADIUS,
    RELEASE,
    RIGHT_LAG,
    RIGHT_MPS,
    RIGHT_TARGET,
    SLIP_KEEP,
    SLIP_L,
    SLIP_L_DRAW,
    SLIP_NOISE,
    SLIP_R,
    SLIP_R_DRAW,
    STATE_SIZE,
    STEP,
    THETA,
    TOUCHING,
    WATTS,
    WHEELBASE,
    X,
    Y,
)
from rdbot.sim.kernels.walkers import walk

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
def gyro_reading(
    state: np.ndarray, turn: float, bias_walk: float, bias_draw: float, noise_draw: float
) -> int:
    """The gyro Z's raw int16 reading of a clockwise turn rate (rad/s), its bias walking by `bias_walk`
    times the standard-normal `bias_draw`, its white noise scaled from `noise_draw`."""
    state[BIAS] += bias_walk * bias_draw
    dps = math.degrees(turn) + state[BIAS] + state[GYRO_NOISE] * noise_draw
    return min(INT16_MAX, max(INT16_MIN, round(dps * state[LSB_PER_DPS])))


@numba.njit(cache=True)
def _wheels(state: np.ndarray, draws: np.ndarray) -> tuple[float, float]:
    state[LEFT_MPS] += (state[LEFT_TARGET] - state[LEFT_MPS]) * state[LEFT_LAG]
    state[RIGHT_MPS] += (state[RIGHT_TARGET] - state[RIGHT_MPS]) * state[RIGHT_LAG]
    state[SLIP_L] = state[SLIP_KEEP] * state[SLIP_L] + state[SLIP_NOISE] * draws[SLIP_L_DRAW]
    state[SLIP_R] = state[SLIP_KEEP] * state[SLIP_R] + state[SLIP_NOISE] * draws[SLIP_R_DRAW]
    ground_l = state[LEFT_MPS] * (1.0 - state[SLIP_L])
    ground_r = state[RIGHT_MPS] * (1.0 - state[SLIP_R])
    return 0.5 * (ground_l + ground_r), (ground_l - ground_r) / state[WHEELBASE]


@numba.njit(cache=True)
def _move(state: np.ndarray, speed: float, turn: float, scene: tuple, people: np.ndarray) -> int:
    dt = state[STEP]
    heading = state[THETA] + 0.5 * turn * dt
    state[THETA] += turn * dt
    if speed == 0.0:
        return track(state, scene, people, state[X], state[Y])
    x = state[X] + speed * dt * math.cos(heading)
    y = state[Y] + speed * dt * math.sin(heading)
    contact = track(state, scene, people, x, y)
    if contact != NO_CONTACT:  # pressed against something: the wheels stop turning over the floor
        state[LEFT_MPS] = 0.0
        state[RIGHT_MPS] = 0.0
        return contact
    state[DISTANCE] += abs(speed) * dt
    state[X] = x
    state[Y] = y
    return NO_CONTACT


@numba.njit(cache=True)
def advance(
    state: np.ndarray, draws: np.ndarray, row: int, field: np.ndarray, discs: np.ndarray, boxes: np.ndarray,
    walkers: np.ndarray,
) -> tuple[int, int, float]:
    """One step of state[STEP] s. Returns the kind of a contact that begins now (else HELD or NO_CONTACT),
    the gyro's raw reading, and the body's ground speed (m/s, forward > 0).

    `draws[row]` holds this step's standard-normal draws (columns SLIP_L_DRAW...); `field`, `discs`
    and `boxes` are the floor's scene (its cell in state[CELL]), passed one by one: numba unboxes
    a tuple slower than its arrays, and this call is made every step. `walkers` is the crowd's.
    """
    scene = (field, state[CELL], discs, boxes)
    step = draws[row]
    speed, turn = _wheels(state, step)
    contact = _move(state, speed, turn, scene, walkers)
    if walkers.shape[0]:
        walk(walkers, scene, state)
    raw = gyro_reading(state, turn, state[BIAS_WALK], step[BIAS_DRAW], step[GYRO_DRAW])
    state[ENERGY] = min(state[CAPACITY], max(0.0, state[ENERGY] - state[WATTS] * state[STEP] / 3600.0))
    return contact, raw, speed
