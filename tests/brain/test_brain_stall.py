"""Stall detection: driving with the odometry counting while no ranger and not the IMU see any motion."""

from __future__ import annotations

import math
import re

from brain_world import KinematicBase, corridor_site
from test_brain_core import NURSE, ORDER, Loop

from rdbot.brain.config import BrainConfig
from rdbot.brain.safety import Ranges
from rdbot.brain.stall import StallDetector
from rdbot.geometry import Pose
from rdbot.protocol import Action, Command
from rdbot.vocab import Request

FWD = Command(Action.FWD)
HELD = Ranges(left=0.6, right=0.9, front=1.20, back=1.40)


def _drive(detector, ranges_at, turn_at=lambda t: 0.0, seconds=4.0, speed=0.4, dt=0.05):
    """Packets every `dt` under FWD, the estimate advancing by the odometry: the first stall, or None."""
    pose, t = Pose(2.0, 1.5, 0.0), 0.0
    while t < seconds:
        t = round(t + dt, 6)
        pose = pose.advanced(speed * dt)
        stall = detector.observe(ranges_at(t), turn_at(t), speed * dt, pose, t)
        if stall is not None:
            return t, stall
    return None


def test_odometry_counting_while_every_ranger_and_the_imu_stay_put_is_a_stall():
    detector = StallDetector(BrainConfig())
    detector.commanded(FWD)
    noise = [0.0, 0.02, -0.02, 0.01]
    found = _drive(detector, lambda t: Ranges(0.6, 0.9, 1.20 + noise[round(t * 20) % 4], 1.40))
    assert found is not None
    t, stall = found
    assert 2.0 <= t <= 2.5
    assert stall.pose.x == 2.0 + 0.4 * 0.05  # where the rangers last agreed: the first packet
    assert math.isclose(stall.claimed_m, 0.4 * (t - stall.since), abs_tol=0.03)


def test_real_motion_changes_a_ranger_and_is_no_stall():
    detector = StallDetector(BrainConfig())
    detector.commanded(FWD)
    assert _drive(detector, lambda t: Ranges(0.6, 0.9, 1.9 - 0.4 * t, 1.40)) is None


def test_without_an_echo_ahead_or_behind_nothing_can_tell_so_nothing_is_claimed():
    detector = StallDetector(BrainConfig())
    detector.commanded(FWD)
    assert _drive(detector, lambda t: Ranges(0.6, 0.9, 2.0, 2.0)) is None  # a long corridor


def test_turning_or_not_driving_is_no_stall():
    turning = StallDetector(BrainConfig())
    turning.commanded(FWD)
    one_degree_now_and_then = lambda t: math.radians(1) if round(t * 20) % 10 == 0 else 0.0  # noqa: E731
    assert _drive(turning, lambda t: HELD, turn_at=one_degree_now_and_then) is None
    stopped = StallDetector(BrainConfig())
    stopped.commanded(FWD)
    stopped.commanded(Command(Action.STOP))
    assert _drive(stopped, lambda t: HELD) is None


def test_a_held_robot_stops_keeps_its_estimate_tells_staff_once_and_backs_off():
    site = corridor_site()
    loop = Loop(site)
    loop.base = KinematicBase(site.markers[29].pose, ranges=lambda pose: (60, 90, 120, 140))
    loop.run(5.0, [ORDER], until=lambda: loop.state == "WAITING_LOADING")
    loop.run(30.0, [Request("kitchen_loaded", NURSE)], until=lambda: loop.state == "GOING_TO_ROOM")
    loop.run(2.0)
    loop.base.held = True
    held_at, since = loop.base.pose, loop.t
    loop.run(30.0)
    snap = loop.core.snapshot()
    assert math.hypot(snap["x"] - held_at.x, snap["y"] - held_at.y) < 0.3, "no runaway estimate"
    alerts = [m.data["msg"] for _, m in loop.messages("alert", since)]
    stuck = [a for a in alerts if "seems stuck at" in a]
    assert len(stuck) == 1, alerts
    x, y = map(float, re.search(r"stuck at \(([-\d.]+), ([-\d.]+)\)", stuck[0]).groups())
    assert math.hypot(x - held_at.x, y - held_at.y) < 0.3
    commands = loop.commands(since)
    first_stop = next(t for t, c in commands if c.action is Action.STOP)
    assert first_stop - since <= 3.0
    backs = [t for t, c in commands if c.action is Action.BACK]
    assert backs and backs[0] - first_stop >= BrainConfig().obstacle_wait_s - 0.3, "waits, then backs off"
    stalls = [m for _, m in loop.messages("nav_event", since) if m.data["kind"] == "stalled"]
    assert stalls, "later stalls of the same leg are told on the event log, not alerted again"
