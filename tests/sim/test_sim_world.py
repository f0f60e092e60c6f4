"""The simulated world on its own: sensors, body, battery, tray and hatch, collisions, reproducibility."""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import numpy as np
import pytest
from sim_floors import MPP, centre_y, corridor_walls

from rdbot.base.hal import WheelDrive
from rdbot.geometry import Pose
from rdbot.sim.floor import Floor
from rdbot.sim.robot import BatteryParams
from rdbot.sim.scenery.obstacles import Box
from rdbot.sim.scenery.people import Pedestrian
from rdbot.sim.sensors import CameraParams, GyroParams, SonarParams
from rdbot.sim.world import Contact, World, WorldParams

STEP = 0.005
FORWARD = WheelDrive(180)
STILL = WheelDrive(0, brake=True)


def run(world: World, seconds: float, left: WheelDrive = STILL, right: WheelDrive | None = None) -> None:
    world.drive(left, left if right is None else right)
    for _ in range(round(seconds / STEP)):
        world.step(STEP)


def quiet(**changes) -> WorldParams:
    """Parameters without sonar dropouts or camera misses, so single readings can be asserted."""
    return WorldParams(sonar=SonarParams(dropout=0.0), camera=CameraParams(miss=0.0), **changes)


def test_rangers_read_no_echo_as_200_and_see_a_trolley(hall):
    open_floor = World(hall, Pose(3.2, 3.2, 0.0), params=quiet())
    assert open_floor.readings().front_cm == 200  # the wall ahead is 2.8 m away, beyond 2 m
    trolley = Floor(hall.walls, MPP, [Box(3.8, 3.2, 0.6, 0.5)])  # its near side at x = 3.5
    world = World(trolley, Pose(2.5, 3.2, 0.0), params=quiet())
    run(world, 0.5)
    assert world.readings().front_cm == pytest.approx(350 - 250 - 22, abs=3)  # from the rim, 22 cm out
    assert world.readings().back_cm == 200  # the west wall is 2.08 m behind the rim


def test_rangers_hold_their_value_between_20_hz_samples(corridor):
    world = World(corridor, Pose(5.0, 1.1, 0.0), seed=4)
    values = []
    for _ in range(40):
        world.step(STEP)
        values.append(world.readings().left_cm)
    changes = sum(1 for a, b in zip(values, values[1:], strict=False) if a != b)
    assert changes <= 4  # 0.2 s: four refreshes at most, the rest held


def test_rangers_drop_out_sometimes_but_read_true_otherwise(corridor):
    world = World(corridor, Pose(5.0, 0.62, 0.0), seed=5, params=WorldParams(sonar=SonarParams(dropout=0.05)))
    lefts = []
    for _ in range(2000):
        world.step(0.01)
        lefts.append(world.readings().left_cm)
    lefts = np.array(lefts[::5])  # one per 20 Hz sample
    assert 0.02 < np.mean(lefts == 200) < 0.1
    assert np.all(np.abs(lefts[lefts != 200] - 20) <= 3)  # 0.62 - 0.22 rim - 0.2 wall = 20 cm


def test_gyro_reads_raw_131_lsb_per_degree_per_second_clockwise_positive(hall):
    world = World(hall, Pose(3.2, 3.2, 0.0), params=WorldParams(gyro=GyroParams(bias_dps=2.0)))
    still = []
    for _ in range(400):
        world.step(STEP)
        still.append(world.gyro_raw)
    assert np.mean(still) == pytest.approx(2.0 * 131, abs=5)  # a still robot reads its bias
    world.drive(WheelDrive(200, True), WheelDrive(200, False))  # pivot clockwise seen from above
    run(world, 1.0, WheelDrive(200, True), WheelDrive(200, False))
    before = world.truth.theta
    turning = []
    for _ in range(200):
        world.step(STEP)
        turning.append(world.gyro_raw)
    rate_dps = math.degrees(world.truth.theta - before) / 1.0
    assert rate_dps > 20  # clockwise: the heading grows (SPEC §3)
    assert np.mean(turning) == pytest.approx(131 * (rate_dps + 2.0), rel=0.03)


def test_gyro_bias_starts_off_zero_and_wanders(hall):
    params = WorldParams(gyro=GyroParams(bias_walk_dps=0.05))
    biases = {World(hall, Pose(3.2, 3.2), seed=s, params=params).gyro_bias_dps for s in range(5)}
    assert len(biases) == 5 and all(b != 0 for b in biases)
    world = World(hall, Pose(3.2, 3.2), seed=1, params=params)
    start = world.gyro_bias_dps
    run(world, 100.0)
    assert world.gyro_bias_dps != start
    assert abs(world.gyro_bias_dps - start) < 3.0  # a slow drift, not a jump


@dataclass(frozen=True)
class _Marker:
    id: int
    x: float
    y: float
    facing: float | None


def _seen(world: World, seconds: float = 1.0) -> set[int]:
    run(world, seconds)
    return {d.marker_id for d in world.take_detections()}


def test_camera_sees_markers_in_its_field_of_view_and_range_only(hall):
    west = math.pi  # markers on the east wall (x = 6.2) face west, toward the robot
    markers = [
        _Marker(1, 6.2, 3.2, west),  # straight ahead, 2.0 m
        _Marker(2, 6.2, 3.2 + 2.0 * math.tan(math.radians(25)), west),  # 25° right: in view
        _Marker(3, 6.2, 3.2 - 2.0 * math.tan(math.radians(40)), west),  # 40° left: outside 60° FOV
        _Marker(4, 4.4, 3.2, west),  # 0.2 m: too close
    ]
    world = World(hall, Pose(4.2, 3.2, 0.0), markers=markers, params=quiet())
    assert _seen(world) == {1, 2}
    far = World(hall, Pose(3.6, 3.2, 0.0), markers=markers[:1], params=quiet())  # 2.6 m: too far
    assert _seen(far) == set()


def test_camera_measures_range_bearing_and_yaw(hall):
    marker = _Marker(7, 6.2, 3.7, math.pi)
    world = World(hall, Pose(4.5, 3.2, 0.1), markers=[marker], params=quiet())
    run(world, 2.0)
    detections = world.take_detections()
    assert 6 <= len(detections) <= 9  # about 4 Hz
    true_range = math.hypot(1.7, 0.5)
    true_bearing = math.atan2(0.5, 1.7) - 0.1
    assert np.median([d.range_m for d in detections]) == pytest.approx(true_range, abs=0.05)
    assert np.median([d.bearing for d in detections]) == pytest.approx(true_bearing, abs=0.03)
    assert np.median([d.yaw for d in detections]) == pytest.approx(math.pi - 0.1 - math.pi, abs=0.06)
    assert world.take_detections() == []  # each frame is reported once


def test_camera_needs_a_clear_line_of_sight_and_a_marker_facing_it(hall):
    marker = _Marker(1, 6.2, 3.2, math.pi)
    blocked = Floor(hall.walls, MPP, [Box(5.2, 3.2, 0.4, 0.6)])  # a trolley between
    assert _seen(World(blocked, Pose(4.2, 3.2, 0.0), markers=[marker], params=quiet())) == set()
    behind_person = World(hall, Pose(4.2, 3.2, 0.0), markers=[marker], params=quiet())
    assert _seen(behind_person, 0.3) == {1}
    behind_person.add_pedestrian(Pedestrian(5.2, 3.2, route=((5.2, 3.2),), yields=True))  # steps in between
    assert _seen(behind_person, 0.3) == set()
    with pytest.raises(ValueError, match="overlap a wall"):
        behind_person.add_pedestrian(Pedestrian(6.3, 3.2))
    oblique = _Marker(1, 6.2, 3.2, math.pi + math.radians(75))  # turned 75° away from the camera
    assert _seen(World(hall, Pose(4.2, 3.2, 0.0), markers=[oblique], params=quiet())) == set()


def test_battery_drains_faster_when_the_motors_work(hall):
    params = WorldParams(battery=BatteryParams(capacity_wh=1.0, start_pct=30.0))
    idle = World(hall, Pose(3.2, 3.2), params=params)
    busy = World(hall, Pose(3.2, 3.2), params=params)
    run(idle, 60.0)
    run(busy, 60.0, WheelDrive(255, True), WheelDrive(255, False))
    assert idle.readings().battery_pct == 30 - 5  # 3 W for 60 s of a 1 Wh battery: 5 %
    assert busy.battery_level < idle.battery_level - 20
    assert busy.readings().battery_pct == round(busy.battery_level)


def test_the_tray_can_only_be_taken_through_an_open_hatch(hall):
    world = World(hall, Pose(3.2, 3.2))
    assert world.readings().button is False
    world.load_tray()
    assert world.readings().button is True
    with pytest.raises(ValueError, match="already"):
        world.load_tray()
    assert world.take_tray() is False  # hatch locked at 0°
    world.move_servo(90)
    world.step(STEP)
    assert not world.hatch_open  # the servo takes its time
    run(world, 0.2)
    assert world.hatch_open and world.take_tray() is True
    assert world.readings().button is False


def test_driving_into_a_wall_is_one_collision_and_the_robot_stops_at_it(corridor):
    world = World(corridor, Pose(19.0, 1.1, 0.0))
    run(world, 8.0, FORWARD)
    assert [c.what for c in world.collisions] == [Contact.WALL]
    assert world.collisions[0].x == pytest.approx(20.2 - 0.22, abs=0.02)
    assert world.truth.x == pytest.approx(20.2 - 0.22, abs=0.02)
    assert world.min_clearance_m == 0.0
    run(world, 1.0, WheelDrive(150, False))  # back off, and in again: a second episode
    run(world, 2.0, FORWARD)
    assert len(world.collisions) == 2


def test_wheels_differ_so_open_loop_forward_drifts(corridor):
    drifts = []
    for seed in range(4):
        world = World(corridor, Pose(1.0, 1.1, 0.0), seed=seed)
        run(world, 6.0, FORWARD)
        drifts.append(world.truth.theta)
    assert len(set(drifts)) == 4 and max(abs(d) for d in drifts) > math.radians(1)


def _trajectory(floor: Floor, seed: int) -> list[tuple[float, ...]]:
    world = World(floor, Pose(1.0, centre_y(1.8), 0.0), seed=seed, people=3)
    out = []
    world.drive(FORWARD, WheelDrive(170))
    for _ in range(1500):
        world.step(STEP)
        out.append((*astuple(world.truth), *astuple(world.readings())[:5], *(p.x for p in world.people)))
    return out


def test_the_same_seed_gives_the_same_world_and_another_seed_another(corridor):
    assert _trajectory(corridor, 11) == _trajectory(corridor, 11)
    assert _trajectory(corridor, 11) != _trajectory(corridor, 12)


def test_steps_are_bounded_and_checked(corridor):
    world = World(corridor, Pose(1.0, 1.1))
    with pytest.raises(ValueError, match="dt must be in"):
        world.step(0.02)
    with pytest.raises(ValueError, match="overlaps a wall"):
        World(corridor, Pose(1.0, 0.3))
    with pytest.raises(ValueError, match="sonar must be one of"):
        world.disable_sonar("top")


def test_open_corridor_walls_let_rangers_see_out_of_the_map_end():
    floor = Floor(corridor_walls(1.8, 6.0, closed_end=False), MPP)
    world = World(floor, Pose(5.0, 1.1, 0.0), params=quiet())
    assert world.readings().front_cm == pytest.approx(640 - 500 - 22, abs=3)  # the raster ends at 6.4 m
