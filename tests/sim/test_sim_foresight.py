"""A pedestrian's foresight: the least gap to the robot ahead, and the way out of its path."""

from __future__ import annotations

import math

import numpy as np

from rdbot.sim.kernels.foresight import LOOK_AHEAD, choose, gap_ahead, give_way

ACCEL, REACH, TOUCH, PERSONAL = 1.5, 1.5, 0.44, 0.15
NO_SHAPES_D, NO_SHAPES_B = np.zeros((0, 3)), np.zeros((0, 5))


def _manner(room: float = 0.24) -> np.ndarray:
    """The crowd's figures in kernels.layout's order: accel, reach, touch, personal, room."""
    return np.array([ACCEL, REACH, TOUCH, PERSONAL, room])


def _open_field() -> tuple[np.ndarray, float]:
    """A 40 m square distance field with no wall nearer than 10 m to its middle."""
    cell = 0.1
    rows = cols = 400
    ys, xs = np.mgrid[0:rows, 0:cols] * cell
    field = np.minimum(np.minimum(xs, ys), np.minimum(cols * cell - xs, rows * cell - ys))
    return field.astype(np.float64), cell


def _scene(field: np.ndarray, cell: float) -> tuple:
    return (np.ascontiguousarray(field), cell, NO_SHAPES_D, NO_SHAPES_B)


def test_the_gap_ahead_is_the_least_distance_at_the_looked_at_moments_less_the_touching_distance():
    # walking at a steady 1 m/s along y = 0 past a robot standing at (1, 0.5)
    gap = gap_ahead((0.0, 0.0, 1.0, 0.0), (1.0, 0.0), (1.0, 0.5, 0.0, 0.0), _manner())
    nearest = min(math.hypot(share * REACH - 1.0, 0.5) for share in LOOK_AHEAD)
    assert math.isclose(gap, nearest - TOUCH)


def test_speeding_up_is_bounded_by_the_acceleration():
    # standing, wanting 1.5 m/s toward a robot 2 m ahead: after 1 s at 1.5 m/s² it is only 0.75 m on
    standing = gap_ahead((0.0, 0.0, 0.0, 0.0), (1.5, 0.0), (2.0, 0.0, 0.0, 0.0), _manner())
    walking = gap_ahead((0.0, 0.0, 1.5, 0.0), (1.5, 0.0), (2.0, 0.0, 0.0, 0.0), _manner())
    assert walking < 0 < standing  # at full pace they would touch it within the horizon; from rest, not


def test_someone_walking_head_on_at_the_robot_steps_out_of_its_way_and_keeps_their_distance():
    scene = _scene(*_open_field())
    me, robot = (20.0, 20.0, 1.2, 0.0), (21.5, 20.0, -0.3, 0.0)  # the robot 1.5 m ahead, coming at 0.3 m/s
    assert gap_ahead(me, (1.2, 0.0), robot, _manner()) < PERSONAL  # going on collides
    ux, uy = give_way(me, (1.2, 0.0), 0.0, 1.2, robot, _manner(), scene)
    assert choose(me, (1.2, 0.0), 1.2, robot, _manner(), scene) == (ux, uy)  # choose asks give_way the same
    assert gap_ahead(me, (ux, uy), robot, _manner()) >= PERSONAL
    assert (ux, uy) != (0.0, 0.0) and abs(uy) > 0.1  # stepped aside rather than froze in its path


def test_no_way_out_through_a_wall():
    field, cell = _open_field()
    xs = np.arange(field.shape[1]) * cell
    scene = _scene(np.minimum(field, xs - 19.7), cell)  # a wall along x = 19.7 m, on the person's left
    me, robot = (20.0, 20.0, 0.0, 1.2), (20.0, 21.5, 0.0, -0.3)  # walking up +y, the robot coming at them
    ways = [give_way(me, (0.0, 1.2), math.pi / 2, 1.2, robot, _manner(room), scene)
            for room in (-math.inf, 0.24)]
    (blind_x, _), (ux, _) = ways
    assert blind_x < 0  # with no regard for walls, the left side comes first
    assert ux > 0  # but the wall is there: they step to the right
