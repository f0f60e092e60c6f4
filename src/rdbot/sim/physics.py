"""The World's per-step physics in one compiled call: wheels, body motion and contact, walkers, gyro, battery.

What changes every step lives in one float64 array, the body `state`, named by the indices below.
The Python objects around it set its inputs when they change (`Wheels.drive` the wheel targets,
the charger the battery's draw) and read its outputs when asked, so a 5 ms step makes a single
call into compiled code instead of a dozen small Python ones. The order of a step, and every
formula, is the one `robot.py` and `sensors.py` document: the wheels follow their targets through
the motor lag and slip, the body moves unless its disc would touch something (a contact: the
wheels stall), the walkers move toward the velocities the crowd chose, the gyro reads the turn,
and the battery spends the step's energy.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim import raycast

# The body's pose and motion.
X, Y, THETA = 0, 1, 2
LEFT_MPS, RIGHT_MPS = 3, 4  # the wheels' speeds over the floor before slip
SLIP_L, SLIP_R = 5, 6  # fractional slip of each wheel (an Ornstein-Uhlenbeck process)
DISTANCE = 7  # the true path length, m
MIN_GAP = 8  # the smallest gap seen between the body and anything, m
TOUCHING = 9  # 1.0 during a contact episode
# What the motor drivers are told, per step of the current length (set by `Wheels`).
LEFT_TARGET, RIGHT_TARGET = 10, 11  # the speeds the drive asks for, m/s, gains included
LEFT_LAG, RIGHT_LAG = 12, 13  # the share of the gap to its target each wheel closes in a step
SLIP_KEEP, SLIP_NOISE = 14, 15  # the slip's decay and noise per step
# Gyro and battery.
BIAS = 16  # the gyro's zero-rate offset, °/s
BIAS_WALK = 17  # its random walk per step, °/s
ENERGY = 18  # the battery's charge, Wh
WATTS = 19  # the power drawn now, net of the charger, W
# Figures that never change.
WHEELBASE, RADIUS, RELEASE = 20, 21, 22  # m; RELEASE: the gap that ends a contact episode
GYRO_NOISE, LSB_PER_DPS, CAPACITY = 23, 24, 25
STEP = 26  # the step's length, s (set when it changes)
CELL = 27  # the floor's distance-field cell, m
ACCEL = 28  # the walkers' bounded acceleration, m/s²
SIZE = 29

# Columns of the per-step draws (one row a step): the body's stream, then the gyro's.
SLIP_L_DRAW, SLIP_R_DRAW, BIAS_DRAW, GYRO_DRAW = 0, 1, 2, 3
DRAWS = 4

INT16_MIN, INT16_MAX = -32768, 32767
NO_CONTACT = -1  # what `track` says when the body is free
HELD = -2  # and when it still touches what it touched before (no new contact episode)


def new_state() -> np.ndarray:
    """A zeroed body state (MIN_GAP infinite: nothing seen yet)."""
    state = np.zeros(SIZE)
    state[MIN_GAP] = math.inf
    return state


@numba.njit(cache=True)
def track(
    state: np.ndarray, x: float, y: float, field: np.ndarray, cell: float,
    discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
) -> int:
    """Record the gap at (x, y); the kind (raycast.WALL...) of a contact beginning there, HELD or NO_CONTACT.

    A contact (the body's disc touching something) holds the body where it was: the caller does
    not move it. The episode ends once the gap opens beyond RELEASE.
    """
    gap, kind, _ = raycast.nearest(field, cell, x, y, discs, boxes, people)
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
def gyro_reading(state: np.ndarray, turn: float, walk: float, bias_draw: float, noise_draw: float) -> int:
    """The gyro Z's raw int16 reading of a clockwise turn rate (rad/s), its bias walking by `walk`
    times the standard-normal `bias_draw`, its white noise scaled from `noise_draw`."""
    state[BIAS] += walk * bias_draw
    dps = math.degrees(turn) + state[BIAS] + state[GYRO_NOISE] * noise_draw
    return min(INT16_MAX, max(INT16_MIN, round(dps * state[LSB_PER_DPS])))


@numba.njit(cache=True)
def _wheels(state: np.ndarray, slip_l_draw: float, slip_r_draw: float) -> tuple[float, float]:
    state[LEFT_MPS] += (state[LEFT_TARGET] - state[LEFT_MPS]) * state[LEFT_LAG]
    state[RIGHT_MPS] += (state[RIGHT_TARGET] - state[RIGHT_MPS]) * state[RIGHT_LAG]
    state[SLIP_L] = state[SLIP_KEEP] * state[SLIP_L] + state[SLIP_NOISE] * slip_l_draw
    state[SLIP_R] = state[SLIP_KEEP] * state[SLIP_R] + state[SLIP_NOISE] * slip_r_draw
    ground_l = state[LEFT_MPS] * (1.0 - state[SLIP_L])
    ground_r = state[RIGHT_MPS] * (1.0 - state[SLIP_R])
    return 0.5 * (ground_l + ground_r), (ground_l - ground_r) / state[WHEELBASE]


@numba.njit(cache=True)
def _move(
    state: np.ndarray, speed: float, turn: float, field: np.ndarray, discs: np.ndarray, boxes: np.ndarray,
    people: np.ndarray,
) -> int:
    dt, cell = state[STEP], state[CELL]
    heading = state[THETA] + 0.5 * turn * dt
    state[THETA] += turn * dt
    if speed == 0.0:
        return track(state, state[X], state[Y], field, cell, discs, boxes, people)
    x = state[X] + speed * dt * math.cos(heading)
    y = state[Y] + speed * dt * math.sin(heading)
    contact = track(state, x, y, field, cell, discs, boxes, people)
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
    people: np.ndarray, motion: np.ndarray,
) -> tuple[int, int, float]:
    """One step of state[STEP] s. Returns the kind of a contact that begins now (else HELD or NO_CONTACT),
    the gyro's raw reading, and the body's ground speed (m/s, forward > 0).

    `draws[row]` holds this step's standard-normal draws (columns SLIP_L_DRAW...); `field`, `discs`
    and `boxes` are the floor's (`raycast`); `people` (x, y, radius) and `motion` the crowd's
    (`people.Crowd`; columns `raycast.VX`..., see `raycast.advance_discs`).
    """
    speed, turn = _wheels(state, draws[row, SLIP_L_DRAW], draws[row, SLIP_R_DRAW])
    contact = _move(state, speed, turn, field, discs, boxes, people)
    dt = state[STEP]
    if people.shape[0]:
        raycast.advance_discs(people, motion, dt, state[ACCEL], field, state[CELL], discs, boxes, state[X],
                              state[Y])
    raw = gyro_reading(state, turn, state[BIAS_WALK], draws[row, BIAS_DRAW], draws[row, GYRO_DRAW])
    state[ENERGY] = min(state[CAPACITY], max(0.0, state[ENERGY] - state[WATTS] * dt / 3600.0))
    return contact, raw, speed
