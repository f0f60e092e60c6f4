"""The charger at the home dock: plugged in near home it fills the battery; driving off pulls the plug."""

from __future__ import annotations

import pytest

from rdbot.base.hal import WheelDrive
from rdbot.geometry import Pose
from rdbot.run.actors import WardHands
from rdbot.sim.robot import BatteryParams
from rdbot.sim.site import world_from_site
from rdbot.sim.world import World, WorldParams
from rdbot.sites import demo_site

STEP = 0.005
HOME = Pose(3.2, 3.2, 0.0)
STILL = WheelDrive(0, brake=True)


def run(world: World, seconds: float, wheel: WheelDrive = STILL) -> None:
    world.drive(wheel, wheel)
    for _ in range(round(seconds / STEP)):
        world.step(STEP)


def test_the_default_charger_fills_the_battery_in_about_an_hour(hall):
    world = World(hall, HOME, params=WorldParams(battery=BatteryParams(start_pct=20.0)))
    world.plug_in()
    run(world, 60.0)
    gained = world.battery_level - 20.0
    assert 1.4 < gained < 1.7  # 40 W in, 3 W idle out, of 40 Wh: about 1.5 % a minute
    assert world.plugged_in


def test_charging_stops_at_full_and_when_unplugged(hall):
    fast = WorldParams(battery=BatteryParams(capacity_wh=1.0, start_pct=90.0, charge_w=60.0))
    world = World(hall, HOME, params=fast)
    world.plug_in()
    run(world, 20.0)
    assert world.battery_level == 100.0 and world.readings().battery_pct == 100
    world.unplug()
    run(world, 12.0)
    assert world.readings().battery_pct == 99  # 3 W for 12 s of a 1 Wh battery: 1 %


def test_the_cable_reaches_only_half_a_metre_from_the_dock(hall):
    world = World(hall, Pose(1.0, 1.0, 0.0), dock=HOME)
    assert not world.at_dock
    with pytest.raises(ValueError, match=r"reaches 0.5 m from the dock at \(3.20, 3.20\) m"):
        world.plug_in()
    assert not world.plugged_in


def test_driving_away_pulls_the_plug_and_the_battery_drains_again(hall):
    world = World(hall, HOME, params=WorldParams(battery=BatteryParams(start_pct=50.0, charge_w=400.0)))
    world.plug_in()
    run(world, 5.0)
    assert world.battery_level > 50.5
    run(world, 3.0, WheelDrive(180))  # about 1 m forward: out of the cable's reach
    assert not world.plugged_in and not world.at_dock
    charged = world.battery_level
    run(world, 1.0, WheelDrive(180))
    assert world.battery_level < charged


def test_a_site_world_docks_at_home_wherever_it_starts():
    site = demo_site()
    home = site.markers[site.kitchen_marker].pose
    world = world_from_site(site, people=0, start=Pose(home.x, home.y - 0.3, home.theta))
    assert world.dock == home and world.at_dock
    world.plug_in()
    assert world.plugged_in


def _plugged_while(world: World, hands: WardHands, seconds: float, wheel: WheelDrive) -> list[bool]:
    world.drive(wheel, wheel)
    plugged = []
    for _ in range(round(seconds / STEP)):
        world.step(STEP)
        hands.step()
        plugged.append(world.plugged_in)
    return plugged


def test_the_ward_hands_plug_in_a_low_robot_standing_at_its_dock_and_unplug_it_when_it_moves(hall):
    world = World(hall, HOME, params=WorldParams(battery=BatteryParams(start_pct=24.0, charge_w=400.0)))
    hands = WardHands(world, HOME)
    standing = _plugged_while(world, hands, 12.0, STILL)
    assert not any(standing[: round(9.9 / STEP)]) and standing[-1]  # after 10 s standing at the dock
    assert world.battery_level > 24.0
    assert not _plugged_while(world, hands, 0.5, WheelDrive(180))[-1]  # it moves: the plug comes out
    full = World(hall, HOME)  # a charged robot is left alone
    assert not any(_plugged_while(full, WardHands(full, HOME), 12.0, STILL))
