"""The real base controller driving the simulated robot through the byte link, with no brain."""

from __future__ import annotations

import json
import math

import pytest
from sim_floors import MPP, centre_y, corridor_walls

from rdbot.base import BaseConfig
from rdbot.base.controller import BaseController
from rdbot.cli import main
from rdbot.geometry import Pose
from rdbot.protocol import Action, Command, Event
from rdbot.sim.drive import drive_base, parse_script
from rdbot.sim.floor import Floor
from rdbot.sim.scenery.people import Pedestrian
from rdbot.sim.world import Contact, World
from rdbot.sites import demo_site


def test_fwd_with_centering_runs_down_a_20_m_corridor_clear_of_the_walls(corridor):
    world = World(corridor, Pose(1.0, centre_y(1.8), 0.0), seed=1)
    run = drive_base(world, BaseController(), parse_script("0:FWD 0"), duration_s=75)
    assert world.truth.x > 18.0 or run.summary()["obstacle_events"] == 1
    assert run.collisions == ()
    assert run.min_clearance_m > 0.03


def test_a_pedestrian_stepping_in_front_stops_the_robot_before_contact(corridor):
    y = centre_y(1.8)
    person = Pedestrian(4.0, 0.45, route=((4.0, y),), speed_mps=1.0, yields=False, start_s=6.0)
    world = World(corridor, Pose(1.0, y, 0.0), seed=2, pedestrians=[person])
    run = drive_base(world, BaseController(), parse_script("0:FWD 0"), duration_s=20)
    events = [s.telemetry.event for s in run.samples]
    assert Event.OBSTACLE in events
    assert run.collisions == ()
    stopped_at = world.truth.x
    assert 4.0 - 0.22 - 0.22 - 0.25 < stopped_at < 4.0 - 0.22 - 0.22  # within 20 cm of the person
    assert max(map(abs, world.wheel_speeds)) < 1e-3  # braked to a stop


def test_without_its_front_ranger_the_base_drives_into_a_dead_end(corridor):
    seen = World(corridor, Pose(17.0, centre_y(1.8), 0.0), seed=3)
    blind = World(corridor, Pose(17.0, centre_y(1.8), 0.0), seed=3)
    blind.disable_sonar("front")
    for world in (seen, blind):
        drive_base(world, BaseController(), parse_script("0:FWD 0"), duration_s=20)
    assert seen.collisions == []
    assert [c.what for c in blind.collisions] == [Contact.WALL]
    assert blind.collisions[0].x == pytest.approx(20.2 - 0.22, abs=0.1)


@pytest.mark.parametrize("x, angle_deg", [(8.40, 55), (8.49, 55), (8.55, 60)])
def test_a_fwd_at_a_shallow_angle_near_a_wall_stops_on_the_side_ranger_before_contact(x, angle_deg):
    # floor-f's Central corridor, its east wall at x = 8.8, heading south 25-35 degrees into it (the
    # 60-minute soak's grazes there): the front cone sees the wall late or not at all, and the
    # centering's turn away swings the round body into it. Without the side stop, each touched it.
    site = demo_site()
    world = World(Floor(site.walls(), site.meters_per_pixel), Pose(x, 28.0, math.radians(angle_deg)),
                  people=0, seed=1)
    base = BaseController(BaseConfig.from_settings(site.base_settings))
    run = drive_base(world, base, parse_script("0:FWD 0"), duration_s=3)
    assert run.collisions == ()
    assert Event.OBSTACLE in [s.telemetry.event for s in run.samples]
    assert max(map(abs, world.wheel_speeds)) < 1e-3  # held: stopped beside the wall


def test_the_same_seed_replays_the_same_run_exactly_and_another_seed_differs(corridor):
    def trajectory(seed: int) -> list[tuple[float, float, float]]:
        world = World(corridor, Pose(1.0, centre_y(1.8), 0.0), seed=seed, people=2)
        run = drive_base(world, BaseController(), parse_script("0:FWD 0, 4:LEFT 30, 6:FWD 150"), 10)
        return [(s.truth.x, s.truth.y, s.truth.theta) for s in run.samples]

    assert trajectory(7) == trajectory(7)
    assert trajectory(7) != trajectory(8)


def test_pivots_turn_by_the_asked_angle_and_the_brain_sees_it_in_telemetry(hall):
    world = World(hall, Pose(3.2, 3.2, 0.0), seed=4)
    run = drive_base(world, BaseController(), parse_script("0:RIGHT 90, 4:LEFT 45"), duration_s=8)
    assert math.degrees(world.truth.theta) == pytest.approx(45, abs=6)
    assert run.samples[-1].telemetry.imu_deg == pytest.approx(45, abs=6)
    assert world.collisions == []


def test_the_watchdog_stops_the_robot_when_the_heartbeat_is_gone(corridor):
    world = World(corridor, Pose(1.0, centre_y(1.8), 0.0), seed=5)
    run = drive_base(world, BaseController(), parse_script("0:FWD 0"), duration_s=6, heartbeat_s=None)
    assert 0.3 * 2 < world.distance_m < 0.31 * 3.3  # about 3 s of driving, then stopped
    assert run.samples[-1].telemetry.delta_cm == 0


def test_delivery_through_the_hatch_ends_in_event_2(hall):
    world = World(hall, Pose(3.2, 3.2, 0.0), seed=6)
    world.load_tray()

    def patient(t: float, w: World) -> None:
        if t > 3.0:
            w.take_tray()

    script = [(0.0, Command(Action.UNLOCK, 123456)), (1.0, Command(Action.OPEN_SERVO))]
    run = drive_base(world, BaseController(), script, duration_s=5, on_step=patient)
    assert Event.HATCH_OPENED in [s.telemetry.event for s in run.samples]
    assert world.lcd[0].strip() == "Bon appetit !"
    assert world.button is False and not world.hatch_open


def test_scripts_are_parsed_with_clear_errors():
    assert parse_script("10:RIGHT 90, 0:fwd, 12:FWD 150") == [
        (0.0, Command(Action.FWD, 0)), (10.0, Command(Action.RIGHT, 90)), (12.0, Command(Action.FWD, 150)),
    ]
    for bad, message in (("FWD 0", "TIME:ACTION"), ("x:FWD", "not seconds"), ("0:JUMP", "unknown action"),
                         ("0:FWD 1 2", "TIME:ACTION"), ("0:FWD fast", "bad argument")):
        with pytest.raises(ValueError, match=message):
            parse_script(bad)


def test_base_sim_command_prints_a_summary_and_writes_json(tmp_path, capsys):
    out = tmp_path / "run.json"
    status = main(["base-sim", "--script", "0:FWD 0", "--duration", "4", "--people", "0",
                   "--start", "15.2,8,90", "--json", str(out)])
    assert status == 0
    printed = capsys.readouterr().out
    assert "final pose: true" in printed and "collisions: 0" in printed
    record = json.loads(out.read_text())
    assert record["site"] == "floor-f" and 0.5 < record["distance_m"] < 1.5
    assert len(record["samples"]) == record["telemetry_packets"]


def test_base_sim_command_refuses_bad_input_in_one_line(capsys):
    assert main(["base-sim", "--script", "0:JUMP"]) == 2
    assert main(["base-sim", "--script", "0:FWD", "--start", "1,2"]) == 2
    assert main(["base-sim", "--script", "0:FWD", "--site", "/nowhere/site.toml"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3 and all(line.startswith("rdbot: error:") for line in errors)


def test_a_start_inside_a_wall_is_refused():
    floor = Floor(corridor_walls(1.8, 4.0), MPP)
    with pytest.raises(ValueError, match="pick a free start pose"):
        World(floor, Pose(0.1, 1.1, 0.0))


def test_the_base_calibrates_away_the_simulated_gyro_bias(hall):
    world = World(hall, Pose(3.2, 3.2, 0.0), seed=9)
    controller = BaseController()
    drive_base(world, controller, [], duration_s=1.0)
    assert controller.gyro_bias_raw == pytest.approx(world.gyro_bias_dps * 131, abs=3)
    assert abs(world.gyro_bias_dps) > 0.1  # there was something to calibrate away
