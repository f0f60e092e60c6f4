"""BrainCore with plain values: a whole delivery, the command cadence, telemetry loss, bad input."""

import json
import math

import pytest
from brain_world import KinematicBase, camera, corridor_site

from rdbot.brain.config import BrainConfig
from rdbot.brain.core import BrainCore
from rdbot.geometry import Detection, Pose
from rdbot.locate import SavedPose
from rdbot.mission import MissionMachine
from rdbot.protocol import Action, Command, Decoder, Telemetry
from rdbot.vocab import Actor, Request, Role

NURSE = Actor(Role.STAFF, "nurse")
PATIENT = Actor(Role.PATIENT, "patient", room="F-024")
ORDER = Request("new_order", NURSE, {"order": {"id": "o1", "room": "F-024"}})


class Loop:
    """The brain and the kinematic base in lock step: telemetry every 50 ms, one brain tick each."""

    def __init__(self, site=None, *, see=True, **core_options):
        self.site = site or corridor_site()
        self.core = BrainCore(self.site, **core_options)
        self.base = KinematicBase(self.site.markers[29].pose)
        self.see = camera(self.site.markers.values()) if see else (lambda pose: [])
        self.t = 0.0
        self.outputs = []  # (t, BrainOutput)
        self.link_up = True

    def run(self, seconds, requests=(), until=None, dt=0.05):
        end = self.t + seconds
        pending = list(requests)
        while self.t < end - 1e-9:
            self.t = round(self.t + dt, 6)
            packet = self.base.advance(dt)
            out = self.core.tick(self.t, packet if self.link_up else b"", self.see(self.base.pose), pending)
            pending = []
            self.base.obey(out.command)
            self.outputs.append((self.t, out))
            if until is not None and until():
                return True
        return False

    @property
    def state(self):
        return self.core.snapshot()["state"]

    def commands(self, since=0.0):
        return [
            (t, command)
            for t, out in self.outputs if t > since
            for command in Decoder(Command).feed(out.command)
        ]

    def messages(self, action, since=0.0):
        return [(t, m) for t, out in self.outputs if t > since for m in out.messages if m.action == action]


def _max_gap(times):
    return max(b - a for a, b in zip(times, times[1:], strict=False))


def test_a_whole_delivery_cycle_with_plain_values():
    loop = Loop()
    assert loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    assert loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    assert loop.run(90.0, until=lambda: loop.state == "WAITING_DELIVERY")
    assert loop.base.pose.distance_to(loop.site.markers[24].pose) <= 0.3
    loop.run(0.5)
    unlock = [c for _, c in loop.commands() if c.action is Action.UNLOCK]
    assert len(unlock) == 3 and len(set(unlock)) == 1  # repeated: a lost packet loses nothing
    code = f"{unlock[0].arg:06d}"
    keys = [Request("keypad", PATIENT, {"key": k}) for k in (*code, "*")]
    loop.run(0.5, keys)
    assert any(c.action is Action.OPEN_SERVO for _, c in loop.commands())
    assert loop.core.snapshot()["hatch"] == "open"
    loop.base.take_tray()
    assert loop.run(5.0, until=lambda: loop.state == "RETURNING_HOME")
    assert [m.data["order"]["id"] for _, m in loop.messages("delivery_confirmed")] == ["o1"]
    assert loop.run(90.0, until=lambda: loop.state == "MISSION_IDLE")
    assert loop.base.pose.distance_to(loop.site.markers[29].pose) <= 0.3
    states = [m.data["state"] for _, m in loop.messages("robot_status")]
    assert states == [
        "GOING_TO_KITCHEN", "WAITING_LOADING", "GOING_TO_ROOM", "WAITING_DELIVERY", "RETURNING_HOME",
        "MISSION_IDLE",
    ]
    times = [t for t, _ in loop.commands()]
    assert _max_gap(times) <= BrainConfig().command_gap_s + 1e-9
    assert not [e for _, out in loop.outputs for e in out.errors]
    json.dumps(loop.core.snapshot())


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.25])
def test_a_command_leaves_at_least_every_half_second_while_waiting(dt):
    loop = Loop()
    loop.run(10.0, dt=dt)  # idle
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    since = loop.t
    loop.run(10.0, dt=dt)  # waiting for loading
    assert loop.state == "WAITING_LOADING"
    waiting = loop.commands(since)
    assert {c.action for _, c in waiting} <= {Action.HEARTBEAT, Action.LCD_MSG}  # no motion at all
    assert sum(c.action is Action.HEARTBEAT for _, c in waiting) >= len(waiting) - 2  # the LCD's repeats
    assert _max_gap([since] + [t for t, _ in waiting]) <= 0.5 + 1e-9
    assert _max_gap([t for t, _ in loop.commands()]) <= 0.5 + 1e-9


def test_robot_pos_is_pushed_five_times_a_second_while_moving_and_tagged_for_the_patient():
    loop = Loop()
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    since = loop.t
    loop.run(10.0)
    pushes = loop.messages("robot_pos", since)
    assert len(pushes) >= 5 * 10 - 1
    assert {m.room for _, m in pushes} == {"F-024"}
    assert all(m.visible_to(PATIENT) for _, m in pushes)
    assert not any(m.visible_to(Actor(Role.PATIENT, "other", room="F-025")) for _, m in pushes)


def test_telemetry_loss_alerts_once_stops_motion_and_recovers():
    loop = Loop()
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    loop.run(3.0)
    assert loop.base.moving
    cut = loop.t
    loop.link_up = False
    loop.run(4.0)
    alerts = [(t, m) for t, m in loop.messages("alert", cut) if m.data["kind"] == "telemetry_lost"]
    assert len(alerts) == 1
    assert alerts[0][0] - cut == pytest.approx(1.0, abs=0.06)
    during = [c.action for t, c in loop.commands(alerts[0][0])]
    assert set(during) == {Action.STOP}
    assert not loop.base.moving
    assert _max_gap([t for t, _ in loop.commands(cut)]) <= 0.5 + 1e-9
    assert loop.core.snapshot()["telemetry"]["ok"] is False
    back = loop.t
    loop.link_up = True
    loop.run(3.0)
    assert [m.data["kind"] for _, m in loop.messages("nav_event", back)].count("telemetry_back") == 1
    assert any(c.action is Action.FWD for _, c in loop.commands(back))
    assert loop.core.snapshot()["telemetry"]["ok"] is True
    assert loop.run(90.0, until=lambda: loop.state == "WAITING_DELIVERY")


def test_while_the_line_is_cut_both_ways_the_estimate_drives_on_with_the_base_and_says_it_guesses():
    loop = Loop()
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    loop.run(3.0)
    assert loop.run(5.0, until=lambda: loop.base.moving and loop.base.received[-1].action is Action.FWD)
    loop.see = lambda pose: []  # no marker fix to hide what the odometry does

    def error():
        snap, truth = loop.core.snapshot(), loop.base.pose
        return math.hypot(snap["x"] - truth.x, snap["y"] - truth.y)

    before, sigma = error(), loop.core.snapshot()["uncertainty_m"]
    obey = loop.base.obey
    loop.base.obey = lambda data: None  # commands are lost too: the base drives on on its last FWD
    loop.link_up = False
    loop.run(2.0)  # within the base's 3 s watchdog (the kinematic base has none)
    driven = 2.0 * loop.base.speed
    assert error() < before + 0.1 * driven  # not left 0.8 m behind
    assert loop.core.snapshot()["uncertainty_m"] >= sigma + 0.9 * driven  # and it says it is a guess
    loop.base.obey, loop.link_up = obey, True
    loop.run(0.05)
    assert error() < before + 0.1 * driven  # the guess taken back, the gap filled in from the drive's speed


def test_bad_requests_get_an_error_and_change_nothing():
    loop = Loop()
    loop.run(1.0)
    bad = [
        Request("new_order", NURSE, {"order": {"id": "o9", "room": "nowhere"}}),
        Request("kitchen_loaded", NURSE),  # out of state
        Request("fly", NURSE),
        Request(["not", "hashable"], NURSE),  # type: ignore[arg-type]
        Request("new_order", PATIENT, {"order": {"id": "o8", "room": "F-024"}}),
        "not a request",
    ]
    since = loop.t
    loop.run(0.05, bad)
    _, out = loop.outputs[-1]
    assert len(out.errors) == len(bad)
    errors = loop.messages("error", since)
    assert len(errors) == len(bad)
    assert [m for _, m in errors if m.visible_to(PATIENT)][0].data["msg"] == out.errors[4]
    assert loop.state == "MISSION_IDLE"
    loop.run(1.0)
    assert loop.commands(since)  # the tick went on commanding the base


def test_detections_recalibrate_report_the_correction_and_unknown_ids():
    loop = Loop(see=False)
    loop.run(0.5)
    before = loop.core.snapshot()
    out = loop.core.tick(loop.t + 0.01, detections=[Detection(201), Detection(99), Detection(24, -1.0, 0.0)])
    fixes = [m.data for m in out.messages if m.action == "recalibration"]
    assert [(f["marker"], f["kind"]) for f in fixes] == [(201, "id_only"), (99, "unknown_marker")]
    marker = loop.site.markers[201].pose
    moved = math.hypot(marker.x - before["x"], marker.y - before["y"])
    assert fixes[0]["correction_m"] == pytest.approx(moved)
    assert "not in this site's registry" in fixes[1]["msg"]
    assert len(out.errors) == 1 and "range_m" in out.errors[0]
    snap = loop.core.snapshot()
    expected = (marker.x, marker.y, math.degrees(marker.theta))
    assert (snap["x"], snap["y"], snap["angle"]) == pytest.approx(expected)
    assert any(m.action == "robot_pos" for m in out.messages)


def test_a_fault_in_the_mission_surfaces_instead_of_becoming_a_refusal():
    site = corridor_site()
    broken = MissionMachine(site.room_markers, code_source=lambda: "not digits")
    loop = Loop(site, mission=broken)
    with pytest.raises(ValueError, match="code_source must return 6 decimal digits"):
        loop.run(0.05, [ORDER])


def test_a_sighting_while_telemetry_is_overdue_does_not_move_the_pose_but_counts_for_arrival():
    loop = Loop(see=False)
    loop.run(0.5)
    before = loop.core.snapshot()
    late = loop.t + 0.1  # two packets overdue: lost on the line, their distance not yet known
    out = loop.core.tick(late, detections=[Detection(201), Detection(24, -1.0, 0.0)])
    assert not [m for m in out.messages if m.action == "recalibration"]
    assert len(out.errors) == 1 and "range_m" in out.errors[0]  # still checked
    snap = loop.core.snapshot()
    assert (snap["x"], snap["y"]) == (before["x"], before["y"])
    out = loop.core.tick(late + 0.01, telemetry=loop.base.advance(0.05), detections=[Detection(201)])
    assert [m.data["marker"] for m in out.messages if m.action == "recalibration"] == [201]


def test_restart_resumes_with_the_given_start_pose():
    site = corridor_site()
    mission = MissionMachine(site.room_markers)
    first = _loaded_and_leaving(site, mission)
    first.run(10.0)
    saved = mission.saved()
    where = first.base.pose
    second = Loop(site, restored=saved, start=Pose(where.x, where.y, where.theta))
    second.base = KinematicBase(where)
    assert second.run(90.0, until=lambda: second.state == "WAITING_DELIVERY")
    assert second.messages("alert")  # the mission says it restarted mid-way


def test_settings_come_from_the_site_and_bad_ones_are_refused():
    loop = Loop(corridor_site(brain={"replan_s": 3.0}))
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    since = loop.t
    loop.run(9.0)
    planned = [m for _, m in loop.messages("nav_event", since) if m.data["kind"] == "planned"]
    assert len(planned) == 3
    with pytest.raises(ValueError, match="replan_seconds"):
        BrainCore(corridor_site(brain={"replan_seconds": 3.0}))


def test_a_truncated_or_corrupted_packet_is_dropped_and_counted():
    loop = Loop()
    good = Telemetry(100, 100, 200, 200, 0, 1, 0, 0, 90).to_bytes()
    bad = bytearray(good)
    bad[3] ^= 0xFF
    loop.core.tick(0.05, bytes(bad) + good[:5])
    loop.core.tick(0.10, good[5:])
    snap = loop.core.snapshot()
    assert snap["telemetry"]["crc_failures"] == 1
    assert snap["telemetry"]["packets"] == 1


def _loaded_and_leaving(site, mission):
    """A brain on `mission` that took ORDER, was loaded, and has just set off for the room."""
    loop = Loop(site, mission=mission)
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    return loop


def _pose_records(loop, since=0.0):
    return [(t, r) for t, out in loop.outputs if t > since for r in out.records if r.kind == "pose"]


def test_the_pose_is_saved_at_most_once_a_second_while_it_changes_and_at_once_when_a_leg_or_a_move_starts():
    loop = Loop()
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    standing = loop.t
    loop.run(5.0)
    assert _pose_records(loop, standing) == []  # standing still: nothing to rewrite
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    leaving = loop.t
    assert [t for t, _ in _pose_records(loop, leaving - 0.01)] == [leaving]  # the state changed
    loop.run(10.0)
    saved = [t for t, _ in _pose_records(loop, leaving)]
    assert len(saved) >= 8
    starts, last = set(), None  # a pivot or a drive setting off: saved at once, as where it ends (below)
    for t, c in loop.commands(leaving):
        if c.action in (Action.LEFT, Action.RIGHT) or (c.action is Action.FWD and last is not Action.FWD):
            starts.add(t)
        if c.action is not Action.HEARTBEAT:
            last = c.action
    assert starts and starts <= set(saved)
    times = [t for t in saved if t not in starts]
    assert all(b - a >= 1.0 - 1e-9 for a, b in zip(times, times[1:], strict=False))
    _, last = _pose_records(loop)[-1]
    loop.base.advance(3.0)  # were the brain to stop now, the base would drive on until its watchdog
    assert (last.data["x"], last.data["y"]) == pytest.approx((loop.base.pose.x, loop.base.pose.y), abs=0.5)


def test_a_restarted_brain_starts_from_the_saved_pose_with_its_uncertainty_grown():
    site = corridor_site()
    mission = MissionMachine(site.room_markers)
    first = _loaded_and_leaving(site, mission)
    first.run(6.0)
    _, record = _pose_records(first)[-1]
    saved = SavedPose.from_data(record.data)
    first.base.advance(3.0)  # the brain is gone: the base drives on until its watchdog stops it
    where = first.base.pose
    second = Loop(site, restored=mission.saved(), last_pose=saved)
    second.base = KinematicBase(where)
    second.run(0.05)
    snap = second.core.snapshot()
    assert math.hypot(snap["x"] - where.x, snap["y"] - where.y) < 0.5  # not the home marker
    assert math.hypot(snap["x"] - site.markers[29].x, snap["y"] - site.markers[29].y) > 1.0
    assert snap["uncertainty_m"] == pytest.approx(saved.position_m + 0.5, abs=0.05)
    assert second.run(90.0, until=lambda: second.state == "WAITING_DELIVERY")


def test_a_brain_that_dies_mid_pivot_leaves_its_successor_facing_where_the_base_ends_the_turn():
    site = corridor_site()
    mission = MissionMachine(site.room_markers)
    first = _loaded_and_leaving(site, mission)
    pivots = (Action.LEFT, Action.RIGHT)
    assert first.run(2.0, until=lambda: any(c.action in pivots for _, c in first.commands(first.t - 0.01)))
    first.run(0.1)  # the brain hangs here, early in the about-turn that leaves the kitchen
    _, record = _pose_records(first)[-1]
    first.base.advance(3.0)  # the base finishes the turn on its own
    where = first.base.pose
    second = Loop(site, restored=mission.saved(), last_pose=SavedPose.from_data(record.data))
    second.base = KinematicBase(where)
    second.run(0.05)
    heading = math.radians(second.core.snapshot()["angle"])
    assert abs(math.degrees(math.remainder(heading - where.theta, math.tau))) < 5.0
    assert second.run(90.0, until=lambda: second.state == "WAITING_DELIVERY")
