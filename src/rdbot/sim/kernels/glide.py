"""The world's physics, compiled: the body over a fixed step or an event span of any length, integrated
exactly, and swept (`World.step` and `World.advance_to` both call `glide`).

Over a step or between two events the motor drivers' targets are constant, so each wheel's speed
is a known exponential toward its target (`robot.Wheels`: the motor lag, or the braking lag while
the brake is on), and with the slip held the heading is closed-form. The position is the integral
of speed · (cos θ, sin θ) along it, taken by 5-point Gauss-Legendre quadrature: exact to rounding
on a line or an arc (the wheels at their targets), and within 1e-12 m over 0.1 s while they are
still closing on them.

The noise and the people live on a grid of `SAMPLE_S` cells from time 0, whatever the steps: each
cell takes its draws (the slip's Ornstein-Uhlenbeck update, the gyro bias's walk and its white
noise) from the next row of the same streams, and the people take their step at each cell's end.
So an event-stepped run and a fixed-step one see the same noise. A step or a span is cut where
cells begin (the slip changes there); the gyro reads its mean turn rate plus the mean of its
cells' bias and noise, rounded to a whole LSB, and each piece's own reading the same way: the
samples the MPU6050 takes over the span, which a base ticking once a span integrates one by one
(so its yaw is the one a base ticking every cell gets, to the bit).

Contact is found by sweeping the robot's disc along each piece of the path against the scene and
the people (each extrapolated along their velocity): conservative advancement, each move no longer
than the gap could close in the time (the bilinear wall field changes at most √2 per metre, a
disc's distance at most 1 per metre of relative motion) and no shorter than `_LEAST_MOVE_M` (10 µm,
so a body sliding along a wall does not creep), so nothing is stepped over. The first time the gap
falls to `_TOUCH` (or below, by at most 10 µm) the body stops there and its wheels stall (as
`body.track` says of a touching point); a body already touching moves only away.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from rdbot.sim.kernels.body import INT16_MAX, INT16_MIN
from rdbot.sim.kernels.geometry import nearest
from rdbot.sim.kernels.layout import (
    BIAS,
    BIAS_DRAW,
    BIAS_RATE,
    CAPACITY,
    CELL,
    DISC_R,
    DISC_X,
    DISC_Y,
    DISTANCE,
    ENERGY,
    GRID_NEXT,
    GRID_NOISE,
    GYRO_DRAW,
    GYRO_NOISE,
    HELD,
    LEFT_MPS,
    LEFT_TARGET,
    LEFT_TAU,
    LSB_PER_DPS,
    MIN_GAP,
    NO_CONTACT,
    PERSON,
    RADIUS,
    RELEASE,
    RIGHT_MPS,
    RIGHT_TARGET,
    RIGHT_TAU,
    SLIP_L,
    SLIP_L_DRAW,
    SLIP_R,
    SLIP_R_DRAW,
    SLIP_STD,
    SLIP_TIME,
    THETA,
    TOUCHING,
    VX,
    VY,
    WATTS,
    WHEELBASE,
    X,
    Y,
)
from rdbot.sim.kernels.walkers import walk

SAMPLE_S = 0.005  # the gyro's sample period the fixed step takes: a span's reading is their mean
_TOUCH = 1e-9  # m: a gap this small is a contact
_PROBE_S = 0.001  # how far a touching body looks ahead to tell whether it is moving away
_LIPSCHITZ = math.sqrt(2.0)  # the bilinear wall field changes at most this much per metre moved
_LEAST_MOVE_M = 1e-5  # the sweep's shortest move: it may overlap a contact by this much before it stops
_ON_GRID = 1e-9  # s: a time this close to a cell's end is on it
_MAX_SWEEPS = 1_000_000  # a graze closer than _TOUCH would otherwise creep on forever
# 5-point Gauss-Legendre on [-1, 1]
_NODES = (-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640)
_WEIGHTS = (0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
            0.2369268850561891)
# The slots of a motion tuple (`_motion`): the start pose, each wheel's start speed, target, lag and
# its share of the speed that reaches the floor (1 - slip), the wheelbase.
_X0, _Y0, _TH0, _VL, _VR, _TL, _TR, _TAUL, _TAUR, _KL, _KR, _BASE = range(12)


@numba.njit(cache=True)
def _run(v0: float, target: float, tau: float, t: float) -> tuple[float, float]:
    """A wheel's speed at t and the distance it has covered by then, from v0, closing on `target`."""
    decay = math.exp(-t / tau)
    return target + (v0 - target) * decay, target * t + (v0 - target) * tau * (1.0 - decay)


@numba.njit(cache=True)
def _at(m: tuple, t: float) -> tuple[float, float]:
    """The body's ground speed and heading t seconds into the span."""
    vl, dl = _run(m[_VL], m[_TL], m[_TAUL], t)
    vr, dr = _run(m[_VR], m[_TR], m[_TAUR], t)
    speed = 0.5 * (m[_KL] * vl + m[_KR] * vr)
    return speed, m[_TH0] + (m[_KL] * dl - m[_KR] * dr) / m[_BASE]


@numba.njit(cache=True)
def _pose(m: tuple, t: float) -> tuple[float, float, float, float]:
    """(x, y, θ, path length) t seconds into the span: the quadrature of the closed-form speed and heading."""
    half = 0.5 * t
    x, y, length = m[_X0], m[_Y0], 0.0
    for i in range(5):
        speed, heading = _at(m, half * (1.0 + _NODES[i]))
        w = half * _WEIGHTS[i]
        x += w * speed * math.cos(heading)
        y += w * speed * math.sin(heading)
        length += w * abs(speed)
    return x, y, _at(m, t)[1], length


@numba.njit(cache=True)
def _gap(scene: tuple, walkers: np.ndarray, radius: float, x: float, y: float, t: float) -> tuple[float, int]:
    """The gap between the body's disc at (x, y) and the nearest thing, the people t s along their way."""
    gap, kind, _ = nearest(scene, walkers[:0], x, y)
    for k in range(walkers.shape[0]):
        d = math.hypot(x - walkers[k, DISC_X] - walkers[k, VX] * t,
                       y - walkers[k, DISC_Y] - walkers[k, VY] * t) - walkers[k, DISC_R]
        if d < gap:
            gap, kind = d, PERSON
    return gap - radius, kind


@numba.njit(cache=True)
def _closing_rate(m: tuple, walkers: np.ndarray) -> float:
    """How fast, at most, the gap can close over the span, m/s (the body's speed bound, the people's)."""
    fastest = 0.0
    for k in range(walkers.shape[0]):
        fastest = max(fastest, math.hypot(walkers[k, VX], walkers[k, VY]))
    left = m[_KL] * max(abs(m[_VL]), abs(m[_TL]))
    right = m[_KR] * max(abs(m[_VR]), abs(m[_TR]))
    return _LIPSCHITZ * 0.5 * (left + right) + fastest


@numba.njit(cache=True)
def sweep(
    m: tuple, span: float, scene: tuple, walkers: np.ndarray, radius: float, ago: float
) -> tuple[float, int, float, float]:
    """Sweep the body's disc along the span's path, the people along their velocities from where they were
    `ago` s before it starts: the first time in [0, span] it touches something (span if never), what (its
    kind, else NO_CONTACT), the smallest gap on the way and the gap where it stops."""
    x, y, _, _ = _pose(m, 0.0)
    gap, kind = _gap(scene, walkers, radius, x, y, ago)
    least = gap
    t = 0.0
    if gap <= _TOUCH:  # touching already: free only if the way leads out
        probe = min(span, _PROBE_S)
        x, y, _, _ = _pose(m, probe)
        ahead, _ = _gap(scene, walkers, radius, x, y, ago + probe)
        if ahead <= gap:
            return 0.0, kind, least, gap
        t, gap = probe, ahead
    rate = _closing_rate(m, walkers)
    if rate <= 0.0:
        return span, NO_CONTACT, least, gap
    for _ in range(_MAX_SWEEPS):
        if t >= span:
            break
        t = min(span, t + max(gap, _LEAST_MOVE_M) / rate)
        x, y, _, _ = _pose(m, t)
        gap, kind = _gap(scene, walkers, radius, x, y, ago + t)
        least = min(least, gap)
        if gap <= _TOUCH:
            return t, kind, least, gap
    return span, NO_CONTACT, least, gap


@numba.njit(cache=True)
def _motion(state: np.ndarray) -> tuple:
    return (state[X], state[Y], state[THETA], state[LEFT_MPS], state[RIGHT_MPS], state[LEFT_TARGET],
            state[RIGHT_TARGET], state[LEFT_TAU], state[RIGHT_TAU], 1.0 - state[SLIP_L], 1.0 - state[SLIP_R],
            state[WHEELBASE])


@numba.njit(cache=True)
def _begin_cell(state: np.ndarray, step: np.ndarray) -> None:
    """A cell of the noise grid begins: the slip's and the gyro's draws of the fixed step it stands for."""
    keep = math.exp(-SAMPLE_S / state[SLIP_TIME])
    noise = state[SLIP_STD] * math.sqrt(1.0 - keep * keep)
    state[SLIP_L] = keep * state[SLIP_L] + noise * step[SLIP_L_DRAW]
    state[SLIP_R] = keep * state[SLIP_R] + noise * step[SLIP_R_DRAW]
    state[BIAS] += state[BIAS_RATE] * math.sqrt(SAMPLE_S) * step[BIAS_DRAW]
    state[GRID_NOISE] = state[BIAS] + state[GYRO_NOISE] * step[GYRO_DRAW]
    state[GRID_NEXT] += SAMPLE_S


@numba.njit(cache=True)
def _segment(state: np.ndarray, span: float, scene: tuple, walkers: np.ndarray, ago: float) -> int:
    """Move the body `span` seconds on its current slip, swept (the people stepped `ago` s before it
    starts); the kind of a contact that begins (else HELD or NO_CONTACT)."""
    m = _motion(state)
    until, kind, least, last = sweep(m, span, scene, walkers, state[RADIUS], ago)
    state[MIN_GAP] = min(state[MIN_GAP], max(least, 0.0))
    x, y, theta, length = _pose(m, until)
    if kind != NO_CONTACT:  # stopped by a contact: the wheels stall there
        if until == 0.0:  # held where it touches: only the heading turns (the disc is round)
            theta = _pose(m, span)[2]
        state[LEFT_MPS] = 0.0
        state[RIGHT_MPS] = 0.0
        contact = HELD if state[TOUCHING] != 0.0 else kind
        state[TOUCHING] = 1.0
    else:
        state[LEFT_MPS] = _run(m[_VL], m[_TL], m[_TAUL], span)[0]
        state[RIGHT_MPS] = _run(m[_VR], m[_TR], m[_TAUR], span)[0]
        contact = NO_CONTACT
        if last > state[RELEASE]:
            state[TOUCHING] = 0.0
    state[X], state[Y], state[THETA] = x, y, theta
    state[DISTANCE] += length
    return contact


@numba.njit(cache=True)
def glide(
    state: np.ndarray, draws: np.ndarray, row: int, field: np.ndarray, discs: np.ndarray, boxes: np.ndarray,
    walkers: np.ndarray, now: float, until: float, samples: np.ndarray,
) -> tuple[int, int, float, int, int]:
    """Advance everything from `now` to `until` (any span > 0: a fixed step or an event span). Returns the
    kind of a contact that begins, else HELD or NO_CONTACT; the gyro's raw reading over the span; the
    body's ground speed; the next unused row of `draws` (one a cell of the noise grid begun); and how
    many rows of `samples` it filled: the gyro's reading over each piece of the span (cut where cells
    begin), as (end time, raw), what the MPU6050's FIFO holds of the span. The people step
    state[STEP] (SAMPLE_S) at each cell's end."""
    scene = (field, state[CELL], discs, boxes)
    theta0 = state[THETA]
    contact = NO_CONTACT
    offsets = 0.0  # the gyro's bias and noise, integrated over the span, ° (÷ span: the mean)
    lsb = state[LSB_PER_DPS]
    pieces = 0
    t = now
    while t < until:
        before = state[THETA]
        if t >= state[GRID_NEXT] - _ON_GRID:
            _begin_cell(state, draws[row])
            row += 1
        end = min(until, state[GRID_NEXT])
        if end > until - _ON_GRID:
            end = until
        ago = t - (state[GRID_NEXT] - SAMPLE_S)
        kind = _segment(state, end - t, scene, walkers, max(ago, 0.0))
        if kind >= 0 and contact < 0 or kind == HELD and contact == NO_CONTACT:
            contact = kind
        piece = end - t
        offset = state[GRID_NOISE] * piece
        offsets += offset
        if pieces < samples.shape[0]:  # each piece's reading as the span's own over one piece reads
            dps = math.degrees(state[THETA] - before) / piece + offset / piece
            samples[pieces, 0] = end
            samples[pieces, 1] = min(INT16_MAX, max(INT16_MIN, round(dps * lsb)))
            pieces += 1
        t = end
        if t >= state[GRID_NEXT] - _ON_GRID and walkers.shape[0]:
            walk(walkers, scene, state)  # the cell ends: the people take their step
    span = until - now
    dps = math.degrees(state[THETA] - theta0) / span + offsets / span
    raw = min(INT16_MAX, max(INT16_MIN, round(dps * lsb)))
    state[ENERGY] = min(state[CAPACITY], max(0.0, state[ENERGY] - state[WATTS] * span / 3600.0))
    speed, _ = _at(_motion(state), 0.0)
    return contact, raw, speed, row, pieces
