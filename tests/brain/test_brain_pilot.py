"""The pilot on a small corridor: plans round a wall, follows, replans, confirms arrival by the marker."""

import math

import pytest
from brain_world import KinematicBase, camera, corridor_site

from rdbot.brain.config import BrainConfig
from rdbot.brain.events import NavEvent
from rdbot.brain.pilot import Pilot, PilotPhase
from rdbot.brain.safety import Ranges, Ranging
from rdbot.geometry import Pose
from rdbot.protocol import Action, Command
from rdbot.protocol.sensed import TelemetryEdge

CONFIG = BrainConfig()


def _ranges(packet: bytes) -> Ranging:
    (sensed,) = TelemetryEdge().feed(packet, 0.0)
    return sensed  # the brain hands the pilot each packet as it is


def _run(pilot, base, start, seconds, see=None, until=None):
    """Drive the pilot against the base with the true pose (no localiser): a list of (t, step)."""
    steps = []
    t = start
    while t < start + seconds - 1e-9:
        packet = b""
        for _ in range(4):  # telemetry at 20 Hz, a navigation step at 5 Hz
            packet = base.advance(0.05)
        t = round(t + 0.2, 6)
        if see is not None:
            for d in see(base.pose):
                pilot.saw(d.marker_id, d.range_m, base.pose, t)
        step = pilot.step(base.pose, _ranges(packet), t)
        base.obey(step.command.to_bytes())
        steps.append((t, step))
        if until is not None and until(step):
            break
    return steps


def _events(steps):
    return [n.event for _, s in steps for n in s.notices]


@pytest.fixture
def walled():
    site = corridor_site(wall=True)
    return site, Pilot(site.grid(), CONFIG)


def test_pilot_plans_round_the_wall_and_reaches_the_goal(walled):
    site, pilot = walled
    goal = site.markers[24].pose
    base = KinematicBase(site.markers[29].pose)
    pilot.go_to(24, goal, 0.0)
    first = _run(pilot, base, 0.0, 0.2)
    assert _events(first)[0] is NavEvent.PLANNED
    grid = site.grid()
    assert all(not grid.blocked[grid.cell_of(x, y)] for x, y in pilot.path)
    assert max(y for _, y in pilot.path) > 1.8  # round the partition, below its end
    steps = _run(pilot, base, 0.2, 120.0, until=lambda s: NavEvent.REACHED in [n.event for n in s.notices])
    assert NavEvent.REACHED in _events(steps)
    assert base.pose.distance_to(goal) <= CONFIG.goal_reach_m
    assert pilot.phase in (PilotPhase.ALIGNING, PilotPhase.SCANNING)


def test_pilot_replans_every_two_seconds_while_driving(walled):
    site, pilot = walled
    base = KinematicBase(site.markers[29].pose)
    pilot.go_to(24, site.markers[24].pose, 0.0)
    steps = _run(pilot, base, 0.0, 10.0)
    planned = [t for t, s in steps for n in s.notices if n.event is NavEvent.PLANNED]
    assert len(planned) == 5
    assert [round(b - a, 6) for a, b in zip(planned, planned[1:], strict=False)] == [2.0] * 4


def test_arrival_is_reported_only_when_the_destination_marker_is_seen():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    goal = site.markers[24].pose
    base = KinematicBase(Pose(goal.x - 3.0, goal.y, 0.0))
    pilot.go_to(24, goal, 0.0)
    steps = _run(pilot, base, 0.0, 60.0, see=camera(site.markers.values()),
                 until=lambda s: pilot.phase is PilotPhase.ARRIVED)
    events = _events(steps)
    assert events.count(NavEvent.ARRIVED) == 1
    assert NavEvent.NO_MARKER not in events
    assert base.pose.distance_to(goal) <= CONFIG.goal_reach_m
    assert steps[-1][1].command == Command(Action.STOP)


class _LosingFirstPivot:
    """A base whose line loses the first pivot command it is sent (a checked command that failed its CRC)."""

    def __init__(self, base):
        self.base, self.lost = base, []

    def __getattr__(self, name):
        return getattr(self.base, name)

    def obey(self, data):
        command = Command.from_bytes(data)
        if command.action in (Action.LEFT, Action.RIGHT) and not self.lost:
            self.lost.append(command)
            data = Command(Action.HEARTBEAT).to_bytes()
        self.base.obey(data)


def test_a_lost_pivot_at_the_goal_is_sent_again_and_the_marker_is_read():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    goal = site.markers[24].pose
    base = _LosingFirstPivot(KinematicBase(Pose(goal.x - 0.1, goal.y, math.pi)))  # at the goal, back to it
    pilot.go_to(24, goal, 0.0)
    steps = _run(pilot, base, 0.0, 60.0, see=camera(site.markers.values()),
                 until=lambda s: pilot.phase is PilotPhase.ARRIVED)
    assert base.lost, "the pivot toward the marker was lost"
    assert NavEvent.ARRIVED in _events(steps) and NavEvent.NO_MARKER not in _events(steps)


def test_goal_reached_without_the_marker_scans_then_says_so():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    goal = site.markers[24].pose
    base = KinematicBase(Pose(goal.x - 2.0, goal.y, 0.0))
    pilot.go_to(24, goal, 0.0)
    steps = _run(pilot, base, 0.0, 40.0)
    events = _events(steps)
    assert events.count(NavEvent.NO_MARKER) == 1
    assert NavEvent.ARRIVED not in events
    reached = next(t for t, s in steps if NavEvent.REACHED in [n.event for n in s.notices])
    told = next(t for t, s in steps if NavEvent.NO_MARKER in [n.event for n in s.notices])
    assert told - reached == pytest.approx(CONFIG.marker_wait_s, abs=0.25)
    turns = [s.command.action for t, s in steps if reached < t < told]
    assert [a for a in turns if a in (Action.LEFT, Action.RIGHT)] == [Action.LEFT, Action.RIGHT, Action.LEFT]
    assert pilot.phase is PilotPhase.UNCONFIRMED
    # a late sighting still confirms the arrival
    pilot.saw(24, 1.0, base.pose, 41.0)
    assert [n.event for n in pilot.step(base.pose, Ranges(1, 1, 2, 2), 41.2).notices] == [NavEvent.ARRIVED]


def test_an_other_marker_or_a_far_sighting_does_not_confirm():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    goal = site.markers[24].pose
    pilot.go_to(24, goal, 0.0)
    pilot.saw(29, 1.0, goal, 0.0)
    pilot.saw(24, 3.0, goal, 0.0)  # beyond marker_range_m
    pilot.saw(24, 1.0, Pose(goal.x - 2.0, goal.y), 0.0)  # not near the goal
    base = KinematicBase(goal)
    steps = _run(pilot, base, 0.0, 1.0)
    assert NavEvent.ARRIVED not in _events(steps)


def test_front_obstacle_stops_waits_then_evades_and_replans():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    trolley_x = 5.0

    def ranges(pose):  # a trolley across the corridor ahead, more room on the right (y down)
        ahead = trolley_x - pose.x if abs(math.cos(pose.theta)) > 0.9 and pose.x < trolley_x else 2.0
        return 60, 120, max(0, min(200, round(ahead * 100))), 200

    base = KinematicBase(Pose(2.0, 1.5, 0.0), ranges)
    pilot.go_to(24, site.markers[24].pose, 0.0)
    steps = _run(pilot, base, 0.0, 30.0, until=lambda s: NavEvent.EVADED in [n.event for n in s.notices])
    events = _events(steps)
    assert NavEvent.OBSTACLE in events and NavEvent.EVADING in events and NavEvent.EVADED in events
    stopped = next(t for t, s in steps if NavEvent.OBSTACLE in [n.event for n in s.notices])
    pivot_t, pivot = next((t, s.command) for t, s in steps if s.command.action in (Action.LEFT, Action.RIGHT)
                          and t > stopped)
    assert pivot == Command(Action.RIGHT, 90)  # right reads 120 cm, left 60 cm
    assert pivot_t - stopped == pytest.approx(CONFIG.obstacle_wait_s, abs=0.25)
    waiting = [s.command.action for t, s in steps if stopped < t < pivot_t]
    assert set(waiting) <= {Action.HEARTBEAT, Action.STOP}
    assert any(s.command.action is Action.FWD for t, s in steps if t > pivot_t)  # the advance
    evaded = [n.event for n in steps[-1][1].notices]
    assert evaded.index(NavEvent.PLANNED) > evaded.index(NavEvent.EVADED)  # replanned from here at once


def test_never_forward_into_a_close_front():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    base = KinematicBase(Pose(2.0, 1.5, 0.0), lambda pose: (100, 100, 15, 200))
    pilot.go_to(24, site.markers[24].pose, 0.0)
    steps = _run(pilot, base, 0.0, 20.0)
    assert all(s.command.action is not Action.FWD for _, s in steps)
    assert NavEvent.OBSTACLE in _events(steps)


def test_unreachable_goal_alerts_once_and_retries():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    pilot.go_to(24, Pose(40.0, 40.0, 0.0), 0.0)  # off the map
    base = KinematicBase(site.markers[29].pose)
    steps = _run(pilot, base, 0.0, 7.0)
    assert _events(steps).count(NavEvent.NO_PATH) == 1
    assert pilot.phase is PilotPhase.NO_PATH
    assert all(s.command.action in (Action.STOP, Action.HEARTBEAT) for _, s in steps)


def test_long_segments_are_cut_so_the_robot_aims_close_ahead():
    site = corridor_site()
    pilot = Pilot(site.grid(), CONFIG)
    pilot.go_to(24, site.markers[24].pose, 0.0)
    pilot.step(Pose(1.0, 1.5, 0.0), Ranges(1, 1, 2, 2), 0.2)
    path = ((1.0, 1.5), *pilot.path)
    steps = [math.dist(a, b) for a, b in zip(path, path[1:], strict=False)]
    assert len(pilot.path) >= 10 and max(steps) <= CONFIG.waypoint_spacing_m + 1e-9
    assert pilot.path[-1] == (site.markers[24].pose.x, site.markers[24].pose.y)


def _lanes(pilot):
    """The rows (rounded metres) the path takes beside the island."""
    return {round(y) for x, y in pilot.path if 4.5 < x < 7.5}


def _evade_in_the_upper_lane(placed=True):
    """Meet an obstacle in the upper lane, wait, evade (pivot, no room ahead): the pilot and its t, lanes."""
    site = corridor_site(island=True)
    pilot = Pilot(site.grid(), CONFIG)
    pilot.go_to(24, site.markers[24].pose, 0.0)
    blocked = Ranges(left=0.5, right=0.3, front=0.15, back=2.0)
    here = Pose(3.5, 0.6, 0.0)  # in the upper lane (y down: above the island), facing +x
    pilot.step(here, Ranges(0.5, 0.3, 2.0, 2.0), 0.2, placed=placed)
    lanes = _lanes(pilot)
    assert pilot.obstacle(blocked, 0.3)
    t = 0.4
    while t < 6.0:
        pilot.step(here, blocked, t, placed=placed)
        t = round(t + 0.2, 6)
    turned = Pose(3.5, 0.6, -math.pi / 2)  # the pivot toward the freer (left) side, then no room ahead
    step = pilot.step(turned, Ranges(0.3, 0.3, 0.25, 2.0), t, placed=placed)
    assert NavEvent.PLANNED in [n.event for n in step.notices]
    return pilot, t, lanes


def test_an_obstacle_that_made_the_robot_evade_is_planned_around_while_remembered():
    pilot, t, lanes = _evade_in_the_upper_lane()
    other = _lanes(pilot)
    assert other and other.isdisjoint(lanes)  # the replan takes the other lane
    later = t + CONFIG.obstacle_memory_s + 1.0  # a replan is due
    pilot.step(Pose(3.5, 0.6, 0.0), Ranges(0.5, 0.3, 2.0, 2.0), later)
    assert _lanes(pilot) == lanes  # forgotten: the short way again


def test_an_obstacle_met_before_a_resumed_brain_sees_a_marker_is_not_remembered():
    pilot, _, lanes = _evade_in_the_upper_lane(placed=False)  # the pose may be off by what the base did alone
    assert _lanes(pilot) == lanes  # no mark where the obstacle only might be: the way stays open
