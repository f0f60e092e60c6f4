"""Pedestrians: they walk the floor without crossing walls or jumping, step aside, and sometimes block."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_floors import MPP, centre_y, corridor_walls

from rdbot.base.controller import BaseController
from rdbot.base.hal import WheelDrive
from rdbot.geometry import Pose
from rdbot.sim.drive import drive_base, parse_script
from rdbot.sim.floor import Floor
from rdbot.sim.scenery.people import Activity, CrowdParams, Pedestrian
from rdbot.sim.world import World, WorldParams

STEP = 0.005


def test_wanderers_keep_off_walls_move_smoothly_and_pause(hall, corridor):
    for floor in (hall, corridor):
        world = World(floor, Pose(1.0, 1.1, 0.0), seed=3, people=6)
        world.drive(WheelDrive(0, brake=True), WheelDrive(0, brake=True))
        before = world.people
        activities = set()
        travelled = np.zeros(6)
        for _ in range(round(60 / STEP)):
            world.step(STEP)
            now = world.people
            for k, (a, b) in enumerate(zip(before, now, strict=True)):
                jump = math.hypot(b.x - a.x, b.y - a.y)
                assert jump <= 1.5 * STEP + 1e-9  # never faster than a brisk walk, never a jump
                assert floor.wall_distance(b.x, b.y) >= b.radius_m - 1e-9  # never inside a wall
                travelled[k] += jump
            activities |= {p.activity for p in now}
            before = now
        assert {Activity.WALKING, Activity.PAUSED} <= activities
        assert np.all(travelled > 2.0)  # everyone got somewhere


def test_people_never_walk_into_a_robot_standing_still(corridor):
    y = centre_y(1.8)
    walker = Pedestrian(8.0, y, route=((2.0, y),), speed_mps=1.3, yields=True)
    world = World(corridor, Pose(5.0, y, 0.0), seed=1, pedestrians=[walker])
    for _ in range(round(10 / STEP)):
        world.step(STEP)
    assert world.collisions == []
    assert world.people[0].x < 5.0 - 1.0  # went round the robot, on to the end of the route


def test_a_yielding_person_steps_aside_and_the_robot_drives_past(corridor):
    y = centre_y(1.8)
    walker = Pedestrian(12.0, y, route=((1.0, y),), speed_mps=1.1, yields=True)
    world = World(corridor, Pose(1.0, y, 0.0), seed=2, pedestrians=[walker])
    run = drive_base(world, BaseController(), parse_script("0:FWD 0"), duration_s=25)
    assert run.collisions == ()
    assert world.truth.x > 7.0  # never stopped for long
    assert world.people[0].x < 2.0  # the person got to the end of their route too


def test_a_blocker_stands_in_the_way_for_a_while_then_lets_the_robot_pass(corridor):
    y = centre_y(1.8)
    params = WorldParams(crowd=CrowdParams(block_s=(4.0, 4.0)))
    blocker = Pedestrian(6.0, y, route=((2.0, y),), speed_mps=1.0, yields=False)
    world = World(corridor, Pose(1.0, y, 0.0), seed=4, params=params, pedestrians=[blocker])
    seen = []
    script = parse_script("0:FWD 0, 12:FWD 0, 20:FWD 0")  # a brain would re-send FWD once the way clears

    def watch(t: float, w: World) -> None:
        seen.append((t, w.people[0].activity, w.truth.x))

    run = drive_base(world, BaseController(), script, duration_s=30, on_step=watch)
    assert any(activity is Activity.BLOCKING for _, activity, _ in seen)
    stopped = [x for t, _, x in seen if 8.0 < t < 10.0]
    assert max(stopped) - min(stopped) < 0.01  # the base's front stop held it while blocked
    assert run.collisions == ()
    assert world.truth.x > world.people[0].x + 1.0 or world.truth.x > 8.0  # then it got past


def test_a_floor_too_small_for_the_crowd_asked_for_is_refused():
    box_room = Floor(corridor_walls(2.0, 2.0), MPP)  # every free place within 1.5 m of its centre
    with pytest.raises(ValueError, match="room for only 0 of 2 pedestrians"):
        World(box_room, Pose(1.2, 1.2), people=2)
    with pytest.raises(ValueError, match="finite metres"):
        Pedestrian(1.0, math.nan)


def test_wanderers_walk_between_the_crowds_places(hall):
    params = WorldParams(crowd=CrowdParams(places=1))  # one place: everyone ends up going there
    world = World(hall, Pose(1.0, 1.1, 0.0), seed=6, params=params, people=3)
    world.drive(WheelDrive(0, brake=True), WheelDrive(0, brake=True))
    paused = []
    for _ in range(round(40 / STEP)):
        world.step(STEP)
        paused += [(p.x, p.y) for p in world.people if p.activity is Activity.PAUSED]
    assert len(paused) > 100
    spread = max(math.dist(a, b) for a in paused[::50] for b in paused[::50])
    assert spread < 2 * CrowdParams().waypoint_m + 0.1  # each paused within reach of the one place
    with pytest.raises(ValueError, match="CrowdParams.places"):
        CrowdParams(places=0)


def _corridor_crowd(rng: np.random.Generator, length_m: float) -> list[Pedestrian]:
    """Walkers coming head-on down the corridor one after another, and others crossing it, at seeded times."""
    def lane() -> float:
        return float(rng.uniform(0.5, 1.7))

    def pace() -> float:
        return float(rng.uniform(0.8, 1.4))

    walkers = [Pedestrian(length_m - 0.5, lane(), route=((0.6, lane()),), speed_mps=pace(),
                          start_s=5.0 * k + float(rng.uniform(0.0, 4.0))) for k in range(12)]
    for _ in range(10):
        x, top = float(rng.uniform(4.0, length_m - 2.0)), bool(rng.random() < 0.5)
        route = ((x + float(rng.uniform(-1.0, 1.0)), 1.75 if top else 0.45),)
        walkers.append(Pedestrian(x, 0.45 if top else 1.75, route=route, speed_mps=pace(),
                                  start_s=float(rng.uniform(0.0, 60.0))))
    return walkers


def _gap_to_people(world: World) -> float:
    truth = world.truth
    return min(math.hypot(p.x - truth.x, p.y - truth.y) - p.radius_m for p in world.people) - 0.22


def test_people_keep_out_of_the_way_of_a_robot_driving_down_a_busy_corridor():
    floor = Floor(corridor_walls(1.8, 30.0), MPP)
    script = parse_script(", ".join(f"{3 * k}:FWD 0" for k in range(24)))  # a brain re-sends FWD after a stop
    blocked, gaps = 0, []
    for seed in range(4):
        world = World(floor, Pose(1.0, centre_y(1.8), 0.0), seed=seed, people=4,
                      pedestrians=_corridor_crowd(np.random.default_rng(seed), 30.0))
        run = drive_base(world, BaseController(), script, duration_s=72,
                         on_step=lambda t, w: round(t / STEP) % 10 or gaps.append(_gap_to_people(w)))
        assert run.collisions == (), (seed, run.collisions)
        assert world.truth.x > 12.0  # it got down the corridor, people letting it by
        blocked += run.summary()["obstacle_events"]
    assert blocked >= 4  # some still stood in its way, and its front stop had to act
    assert np.mean(np.array(gaps) < 0.05) < 0.02  # rarely within 5 cm of its body (blockers it drove up to)


def test_walkers_skipping_the_floor_lookup_make_exactly_the_moves_of_measuring_every_step(hall):
    """A walker's known clearance lets most steps skip the field; it must never change a move, even for
    people walking straight at a wall (they are stopped, and slide along it) or wandering."""
    from rdbot.sim.kernels import layout

    at_walls = [Pedestrian(3.0, 3.0 + 0.5 * k, route=((3.0 + 9.0 * math.cos(a), 3.0 + 9.0 * math.sin(a)),))
                for k, a in enumerate((0.1, 1.9, 3.5, 4.9))]
    worlds = [World(hall, Pose(1.0, 1.1, 0.0), seed=5, people=2, pedestrians=at_walls) for _ in range(2)]
    skipping, measuring = worlds
    for world in worlds:
        world.drive(WheelDrive(0, brake=True), WheelDrive(0, brake=True))
    for _ in range(round(12 / STEP)):
        measuring._crowd.walkers[:, layout.ROOM] = -math.inf  # forget the clearance: measure every move
        skipping.step(STEP)
        measuring.step(STEP)
        assert skipping.people == measuring.people
    for person in skipping.people[:4]:  # they got to the walls of the hall (x and y in 0.2..6.2)
        assert min(person.x - 0.2, 6.2 - person.x, person.y - 0.2, 6.2 - person.y) < person.radius_m + 0.05
