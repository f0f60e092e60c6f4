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
SIZE = 26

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
def gyro_reading(state: np.ndarray, turn: float, walk: float, noise: np.ndarray, at: int) -> int:
    """The gyro Z's raw int16 reading of a clockwise turn rate (rad/s), its bias walking by `walk`."""
    state[BIAS] += walk * noise[at]
    dps = math.degrees(turn) + state[BIAS] + state[GYRO_NOISE] * noise[at + 1]
    return min(INT16_MAX, max(INT16_MIN, round(dps * state[LSB_PER_DPS])))


@numba.njit(cache=True)
def _wheels(state: np.ndarray, noise: np.ndarray, at: int) -> tuple[float, float]:
    state[LEFT_MPS] += (state[LEFT_TARGET] - state[LEFT_MPS]) * state[LEFT_LAG]
    state[RIGHT_MPS] += (state[RIGHT_TARGET] - state[RIGHT_MPS]) * state[RIGHT_LAG]
    state[SLIP_L] = state[SLIP_KEEP] * state[SLIP_L] + state[SLIP_NOISE] * noise[at]
    state[SLIP_R] = state[SLIP_KEEP] * state[SLIP_R] + state[SLIP_NOISE] * noise[at + 1]
    ground_l = state[LEFT_MPS] * (1.0 - state[SLIP_L])
    ground_r = state[RIGHT_MPS] * (1.0 - state[SLIP_R])
    return 0.5 * (ground_l + ground_r), (ground_l - ground_r) / state[WHEELBASE]


@numba.njit(cache=True)
def _move(
    state: np.ndarray, dt: float, speed: float, turn: float, field: np.ndarray, cell: float,
    discs: np.ndarray, boxes: np.ndarray, people: np.ndarray,
) -> int:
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
    state: np.ndarray, dt: float, body_noise: np.ndarray, body_at: int, gyro_noise: np.ndarray, gyro_at: int,
    field: np.ndarray, cell: float, discs: np.ndarray, boxes: np.ndarray,
    people: np.ndarray, velocities: np.ndarray, wanted: np.ndarray, keep_off: np.ndarray, accel: float,
) -> tuple[int, int, float]:
    """One step of `dt` s. Returns the kind of a contact that begins now (else HELD or NO_CONTACT), the
    gyro's raw reading, and the body's ground speed (m/s, forward > 0).

    `body_noise[body_at:body_at + 2]` and `gyro_noise[gyro_at:gyro_at + 2]` are this step's
    standard-normal draws of the body's and the gyro's streams; `people`, `velocities`, `wanted`
    and `keep_off` are the crowd's (see `raycast.advance_discs`).
    """
    speed, turn = _wheels(state, body_noise, body_at)
    contact = _move(state, dt, speed, turn, field, cell, discs, boxes, people)
    if people.shape[0]:
        raycast.advance_discs(people, velocities, wanted, people[:, 2], dt, accel, field, cell, discs, boxes,
                              state[X], state[Y], keep_off)
    raw = gyro_reading(state, turn, state[BIAS_WALK], gyro_noise, gyro_at)
    state[ENERGY] = min(state[CAPACITY], max(0.0, state[ENERGY] - state[WATTS] * dt / 3600.0))
    return contact, raw, speed
