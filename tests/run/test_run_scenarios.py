"""The scenario suite: whole deliveries in the simulated hospital, through the real wire, in virtual time.

Each scenario asserts its outcome, zero collisions, and that the store lost nothing: every order
placed is stored with its whole chain of custody, and no audit row is written twice.
"""

from __future__ import annotations

import collections
import math

import numpy as np
import pytest

from rdbot.protocol import LinkFaults
from rdbot.run import scenario
from rdbot.run.lockstep import NURSE, SimOptions, Simulation
from rdbot.sim.robot import BatteryParams
from rdbot.sim.scenery.obstacles import Box
from rdbot.sim.world import WorldParams
from rdbot.sites import demo_site
from rdbot.vocab import Request

SITE = demo_site()


def _simulate(tmp_path, **options) -> Simulation:
    return scenario.simulation(SITE, tmp_path, SimOptions(**options))


def _run(tmp_path, max_sim_s=None, **options):
    sim = _simulate(tmp_path, **options)
    result = scenario.run(sim, max_sim_s=max_sim_s)
    return sim, result


def _assert_store_complete(sim: Simulation, delivered: int) -> None:
    orders = sim.store.orders()
    assert len(orders) == len(sim.options.orders), "every order placed is in the store"
    assert sum(o.order.status == "delivered" for o in orders) == delivered
    audit = sim.store.audit(limit=100_000)
    ids = [row.id for row in audit]
    assert len(ids) == len(set(ids)), "no audit row is written twice"
    events = collections.Counter((row.order_id, row.event) for row in audit)
    for stored in orders:
        assert events[(stored.order.id, "created")] == 1
        if stored.order.status == "delivered":
            for event in ("loaded", "hatch_opened", "tray_removed", "delivered"):
                assert events[(stored.order.id, event)] == 1, event


@pytest.mark.parametrize("room", list(SITE.rooms))
def test_a_delivery_reaches_every_room(tmp_path, room):
    sim, result = _run(tmp_path, seed=3, orders=(room,))
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    assert result["final_state"] == "MISSION_IDLE"
    assert math.hypot(sim.world.truth.x - 13.22, sim.world.truth.y - 55.3) < 1.0, "back home"
    _assert_store_complete(sim, delivered=1)


def test_three_deliveries_among_people_in_the_corridors(tmp_path):
    sim, result = _run(tmp_path, seed=7, people=6, orders=("F-032", "F-024", "F-041"))
    assert result["delivered"] == 3, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    assert result["min_clearance_m"] > 0
    _assert_store_complete(sim, delivered=3)


def test_the_same_seed_gives_the_same_run(tmp_path):
    first = _run(tmp_path / "a", seed=11, people=2, orders=("F-030",))[1]
    second = _run(tmp_path / "b", seed=11, people=2, orders=("F-030",))[1]
    keep = ("delivered", "sim_s", "distance_m", "loc_error_mean_m", "min_clearance_m")
    assert {k: first[k] for k in keep} == {k: second[k] for k in keep}


def test_dropped_and_corrupted_bytes_do_not_stop_a_delivery(tmp_path):
    faults = LinkFaults(drop_rate=0.002, flip_rate=0.0005)
    sim, result = _run(tmp_path, seed=5, orders=("F-032",), faults=faults)
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0
    errors = result["protocol_errors"]
    assert errors["telemetry_crc_failures"] + errors["telemetry_dropped_bytes"] > 0, "faults happened"
    _assert_store_complete(sim, delivered=1)


def _driving_moment(tmp_path, **options) -> float:
    """A time when the robot drives straight at speed toward the room (found on a clean line).

    A cut draws nothing from the link's random stream, so until it starts the faulty run is the
    same as this one to the last bit.
    """
    probe = _simulate(tmp_path, **options)
    assert probe.run_for(300.0, until=lambda: probe.state == "GOING_TO_ROOM")
    assert probe.run_for(120.0, until=lambda: min(probe.world.wheel_speeds) > 0.25 and probe.now > 60.0)
    return round(probe.now, 3)


def test_a_five_second_cut_stops_the_base_alerts_staff_and_the_delivery_resumes(tmp_path):
    options = {"seed": 2, "orders": ("F-041",)}
    cut_at = _driving_moment(tmp_path / "probe", **options)
    sim = _simulate(tmp_path / "run", faults=LinkFaults(cuts=((cut_at, 5.0),)), **options)
    watch = scenario.Scenario(sim)
    sim.run_for(cut_at + 2.5)  # 2.5 s into the cut: the base's 3 s watchdog has not fired yet
    assert max(abs(v) for v in sim.world.wheel_speeds) > 0.05, "still moving on its last command"
    sim.run_for(1.0)  # 3.5 s into the cut: it has
    assert max(abs(v) for v in sim.world.wheel_speeds) < 0.02, "the base stopped within 3 s"
    alerts = [m for t, m in sim.messages if m.action == "alert" and cut_at <= t <= cut_at + 5.0]
    assert alerts, "staff were alerted of the lost link"
    result = watch.run()
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0
    _assert_store_complete(sim, delivered=1)


def test_a_trolley_blocking_a_corridor_is_evaded_and_the_robot_finds_another_way(tmp_path):
    # The right-hand corridor (x from about 14.3 to 16.1 m) blocked wall to wall at y = 45 m.
    trolley = Box(15.2, 45.0, 2.0, 0.6, 0.0)
    sim, result = _run(tmp_path, seed=4, orders=("F-041",), obstacles=(trolley,), max_sim_s=1500)
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    said = [m.data for _, m in sim.messages if m.action in ("alert", "nav_event")]
    assert said, "the obstacle was reported"
    _assert_store_complete(sim, delivered=1)


def test_low_battery_at_home_holds_the_robot_until_it_is_charged(tmp_path):
    fast_charger = WorldParams(battery=BatteryParams(charge_w=2000.0))  # 19 % to 80 % in under a minute
    sim = _simulate(tmp_path, seed=1, orders=("F-032",), battery_pct=19.5, world=fast_charger)
    seen: list[tuple[float, str, int, bool]] = []  # what the nurse's dashboard says, and the robot's truth
    sim.service.subscribe(lambda m: m.action == "robot_status" and seen.append(
        (sim.now, m.data["state"], sim.world.battery_pct, sim.world.plugged_in)))
    result = scenario.run(sim, max_sim_s=900)
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    assert result["final_state"] == "MISSION_IDLE"
    states = [state for _, state, _, _ in seen]
    waited = states.index("NEEDS_CHARGE")  # at once: the gauge reads 19 %, and the order placed at 1 s waits
    left = states.index("GOING_TO_KITCHEN")  # charged: back to MISSION_IDLE, which starts the order at once
    assert waited < left and all(state == "NEEDS_CHARGE" for state in states[waited:left])
    assert seen[waited][0] < 1.0 and seen[left][2] >= 80, "held until the charged level"
    assert all(pct >= 80 for _, state, pct, _ in seen if state == "GOING_TO_KITCHEN")
    log = dict((what, t) for t, what in sim.people.log)
    assert seen[waited][0] < log["charger plugged in"] < log["charger unplugged"] == seen[left][0]
    assert log["charger unplugged"] < log["tray loaded"], "unplugged before it set off"
    assert not sim.world.plugged_in
    _assert_store_complete(sim, delivered=1)


def test_a_leg_not_finished_in_ten_minutes_is_cancelled_and_the_robot_returns_home(tmp_path):
    # The only way into F-041's lobby (x 7.0-8.8 m, y 2.5-4.5 m) is walled off by a trolley.
    trolley = Box(7.9, 3.0, 2.0, 0.6, 0.0)
    sim, result = _run(tmp_path, seed=6, orders=("F-041",), obstacles=(trolley,), max_sim_s=1500)
    assert result["delivered"] == 0
    assert result["deliveries"][0]["status"] == "failed", result["deliveries"]
    assert result["collisions"] == 0
    assert result["final_state"] in ("MISSION_IDLE", "NEEDS_CHARGE")


def test_cancel_mid_way_returns_home_with_the_tray_and_alerts(tmp_path):
    sim = _simulate(tmp_path, seed=8, orders=("F-041",))
    watch = scenario.Scenario(sim)
    assert sim.run_for(300.0, until=lambda: sim.state == "GOING_TO_ROOM")
    sim.run_for(20.0)
    sim.request(Request("order_cancelled", NURSE, {"id": "order-001"}))
    result = watch.run()
    assert result["deliveries"][0]["status"] == "cancelled"
    assert result["final_state"] == "MISSION_IDLE"
    assert sim.world.button, "the tray came back home, still aboard"
    assert result["collisions"] == 0
    _assert_store_complete(sim, delivered=0)


def test_the_brain_killed_mid_mission_resumes_from_the_store(tmp_path):
    sim = _simulate(tmp_path, seed=9, orders=("F-032", "F-030"))
    watch = scenario.Scenario(sim)
    assert sim.run_for(300.0, until=lambda: sim.state == "GOING_TO_ROOM")
    sim.run_for(15.0)
    sim.restart_brain()
    result = watch.run()
    assert result["delivered"] == 2, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    _assert_store_complete(sim, delivered=2)
    resumed = [row.detail for row in sim.store.audit(limit=1000) if row.event == "resumed"]
    assert "restarted in GOING_TO_ROOM" in resumed


def test_a_brain_restarted_at_the_door_with_its_tray_gone_holds_the_order_and_delivers_nothing(tmp_path):
    sim = _simulate(tmp_path, seed=3, scripted=False)  # only the ward's hands: nobody types a code
    sim.order("F-030", "T1")
    assert sim.run_for(120.0, until=lambda: sim.state == "WAITING_LOADING" and sim.world.button)
    sim.run_for(1.0)  # the brain reads the button
    sim.request(Request("kitchen_loaded", NURSE))
    assert sim.run_for(300.0, until=lambda: sim.state == "WAITING_DELIVERY")
    sim.world.button = False  # the tray taken through a forced hatch while the brain was down
    sim.restart_brain()
    sim.run_for(5.0)
    assert sim.state == "HELD"
    assert any(m.action == "alert" and m.data["msg"].startswith("tray missing after restart: order T1")
               for _, m in sim.messages)
    code = sim.store.order("T1").order.code
    for key in [*code, "*"]:
        sim.request(Request("keypad", NURSE, {"key": key}))
    sim.run_for(5.0)
    assert sim.store.order("T1").order.status == "loaded"
    assert not [row for row in sim.store.audit(limit=1000) if row.event == "delivered"]


def test_the_brain_killed_mid_corridor_resumes_from_its_saved_pose(tmp_path):
    sim = _simulate(tmp_path, seed=4, orders=("F-041",))
    watch = scenario.Scenario(sim)
    assert sim.run_for(300.0, until=lambda: sim.state == "GOING_TO_ROOM")
    sim.run_for(60.0)
    truth_then = sim.world.truth
    home = SITE.markers[SITE.kitchen_marker]
    assert math.hypot(truth_then.x - home.x, truth_then.y - home.y) > 5.0, "well away from the kitchen"
    sim.restart_brain()
    assert sim.localisation_error() < 1.0, "the new brain's first estimate is the saved pose, not home"
    result = watch.run()
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    _assert_store_complete(sim, delivered=1)


def test_a_brain_hung_mid_turn_is_resumed_facing_the_right_way_and_takes_the_short_way(tmp_path):
    # The supervisor's panic reset as `rdbot brain` does it: the loop stops ticking while the base
    # finishes the about-turn it was told to make at the kitchen, then a new brain resumes from the
    # store. Resumed with the heading of before the turn, it drove into the wall, marked the corridor
    # to F-030 as blocked, and went round the whole floor (65 m instead of 11).
    sim = _simulate(tmp_path, seed=0, orders=("F-030",))
    watch = scenario.Scenario(sim)
    assert sim.run_for(300.0, until=lambda: sim.state == "GOING_TO_ROOM")
    sim.run_for(0.5)
    sim.hang_brain(4.0)
    sim.step()
    heading_error = math.degrees(math.radians(sim.service.core.snapshot()["angle"]) - sim.world.truth.theta)
    assert abs(math.remainder(heading_error, 360.0)) < 15.0
    result = watch.run()
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    assert result["distance_m"] < 20.0, "there and back, not round the floor"
    assert sim.brain_restarts == 1
    _assert_store_complete(sim, delivered=1)


def test_parked_trolleys_are_seeded_and_clear_of_home():
    from rdbot.run.lockstep import parked_trolleys

    home = SITE.markers[SITE.kitchen_marker].pose
    a = parked_trolleys(SITE, 3, np.random.default_rng(1), (home,))
    b = parked_trolleys(SITE, 3, np.random.default_rng(1), (home,))
    assert a == b and len(a) == 3
    assert all(math.hypot(t.x - home.x, t.y - home.y) >= 2.5 for t in a)
