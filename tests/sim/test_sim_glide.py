"""Event stepping's world (`World.advance_to`, `kernels.glide`): exact motion over any span, swept contact."""

from __future__ import annotations

import math

import pytest
from sim_floors import centre_y, corridor_walls

from rdbot.base.hal import WheelDrive
from rdbot.geometry import Pose
from rdbot.sim.floor import Floor
from rdbot.sim.robot import BodyParams
from rdbot.sim.scenery.obstacles import Disc
from rdbot.sim.world import Contact, World, WorldParams

WIDTH, LENGTH = 2.0, 12.0
Y0 = centre_y(WIDTH)
EXACT = WorldParams(body=BodyParams(slip_std=0.0, gain_error_std=0.0))  # no noise in the body's motion
FULL, TURNING = WheelDrive(255, True, False), WheelDrive(120, True, False)


START = Pose(1.0, Y0, 0.0)


def _world(obstacles=(), params=EXACT, start=START) -> World:
    return World(Floor(corridor_walls(WIDTH, LENGTH), 0.02, obstacles), start, params=params, seed=2)


def _glide(world: World, seconds: float, span: float) -> None:
    end = world.now + seconds
    while world.now < end - 1e-12:
        world.advance_to(min(end, world.now + span))


def _fixed(world: World, seconds: float, dt: float) -> None:
    end = world.now + seconds
    while world.now < end - 1e-12:
        world.step(min(dt, end - world.now))


def test_the_motion_over_a_span_does_not_depend_on_how_it_is_cut():
    poses = []
    for span in (0.003, 0.05, 0.25):
        world = _world()
        world.drive(FULL, TURNING)  # an arc, the wheels closing on their targets through the motor lag
        _glide(world, 2.0, span)
        poses.append((world.truth, world.distance_m))
    (first, length), *others = poses
    for pose, other_length in others:
        assert math.hypot(pose.x - first.x, pose.y - first.y) < 1e-9
        assert abs(pose.theta - first.theta) < 1e-9 and abs(other_length - length) < 1e-9


def test_a_fixed_step_of_any_length_is_the_exact_motion_with_the_same_noise():
    """The fixed step integrates as a span does, and the slip and the gyro's noise live on the 5 ms grid
    whatever the step: 10, 5, 3 (across the grid's cells) and 1 ms steps end where 0.1 s spans do."""
    exact = _world(params=WorldParams())  # slip, gain errors and gyro noise drawn from seed 2
    exact.drive(FULL, TURNING)
    _glide(exact, 2.0, 0.1)
    assert exact.truth.y - Y0 > 0.1, "the arc turned"
    for dt in (0.01, 0.005, 0.003, 0.001):
        world = _world(params=WorldParams())
        world.drive(FULL, TURNING)
        _fixed(world, 2.0, dt)
        pose, other = world.truth, exact.truth
        assert math.hypot(pose.x - other.x, pose.y - other.y) < 1e-9, dt
        assert abs(pose.theta - other.theta) < 1e-9 and abs(world.distance_m - exact.distance_m) < 1e-9, dt
        assert world.gyro_bias_dps == exact.gyro_bias_dps, "the same bias walk"


def _sampled_xs(seconds: float) -> list[float]:
    """Where the robot's centre is on the 5 ms grid, driving straight at full speed (nothing in its way)."""
    world = _world()
    world.drive(FULL, FULL)
    xs = []
    for _ in range(round(seconds / 0.005)):
        world.step(0.005)
        xs.append(world.truth.x)
    return xs


def test_a_thin_obstacle_between_two_sampled_positions_stops_both_steppings():
    """A 4 mm pole grazed by 1 µm between two of the 5 ms grid's positions: a step that only looked at
    where it ends would never touch it; the sweep (fixed step and event span alike) stops the robot on it."""
    xs = _sampled_xs(6.0)
    k = next(i for i, x in enumerate(xs) if x > 3.0)  # well after the wheels reached full speed
    assert xs[k] - xs[k - 1] > 2.2e-3, "a 5 ms step at full speed covers more than 2.2 mm"
    pole = Disc((xs[k - 1] + xs[k]) / 2, Y0 + 0.22 + 0.002 - 1e-6, 0.002)  # 4 mm wide, overlapping by 1 µm
    gaps = [math.hypot(x - pole.x, Y0 - pole.y) - pole.radius - 0.22 for x in xs]
    assert min(gaps) > 0, "no position on the 5 ms grid touches it"
    fixed, swept = _world((pole,)), _world((pole,))
    for world in (fixed, swept):
        world.drive(FULL, FULL)
    _fixed(fixed, 6.0, 0.005)
    _glide(swept, 6.0, 0.05)
    for world in (fixed, swept):
        assert [c.what for c in world.collisions] == [Contact.OBSTACLE]
        assert world.collisions[0].x == pytest.approx(pole.x, abs=0.01), "stopped where it touched"
        assert world.truth.x < pole.x and world.wheel_speeds == (0.0, 0.0)
    assert math.hypot(fixed.truth.x - swept.truth.x, fixed.truth.y - swept.truth.y) < 1e-9, "the same place"


def test_a_body_against_a_wall_stays_held_and_backs_away_freely():
    world = _world(start=Pose(10.0, Y0, 0.0), params=WorldParams())
    world.drive(FULL, FULL)
    _glide(world, 8.0, 0.05)
    assert [c.what for c in world.collisions] == [Contact.WALL]
    held = world.truth
    assert LENGTH + 0.2 - held.x == pytest.approx(0.22, abs=2e-5), "touching the end wall (to 10 µm)"
    _glide(world, 1.0, 0.05)
    assert world.truth.x == held.x and len(world.collisions) == 1
    back = WheelDrive(200, False, False)
    world.drive(back, back)
    _glide(world, 2.0, 0.05)
    assert world.truth.x < held.x - 0.3 and len(world.collisions) == 1


def test_a_span_out_of_bounds_is_refused_with_its_length():
    world = _world()
    with pytest.raises(ValueError, match="span must be in"):
        world.advance_to(world.now)
    with pytest.raises(ValueError, match="span must be in"):
        world.advance_to(world.now + 1.0)
