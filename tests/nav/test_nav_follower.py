"""rdbot.nav.PathFollower: 200 ms steps, pivot toward the waypoint, FWD when aligned, STOP at the end."""

import math

import numpy as np
import pytest

from rdbot.geometry import Pose
from rdbot.nav import FollowerConfig, PathFollower, astar, waypoints
from rdbot.protocol import Action, Command


def follower(*points, **config):
    f = PathFollower(FollowerConfig(**config))
    f.set_path(points)
    return f


def test_waypoint_clockwise_pivots_right():
    # Facing +x; +y points down the map, so (0, 2) is a quarter turn clockwise.
    assert follower((0.0, 2.0)).step(Pose(0, 0, 0), 0.0) == Command(Action.RIGHT, 90)


def test_waypoint_counter_clockwise_pivots_left():
    assert follower((0.0, -2.0)).step(Pose(0, 0, 0), 0.0) == Command(Action.LEFT, 90)


def test_pivot_takes_the_short_way_round():
    # Facing down (θ = 90°), a waypoint up-left at 225° is 135° clockwise, i.e. 135° on the right.
    assert follower((-2.0, -2.0)).step(Pose(0, 0, math.pi / 2), 0.0) == Command(Action.RIGHT, 135)
    assert follower((2.0, -2.0)).step(Pose(0, 0, math.pi / 2), 0.0) == Command(Action.LEFT, 135)


@pytest.mark.parametrize(
    ("degrees", "expected"),
    [(0, Command(Action.FWD, 0)), (19.9, Command(Action.FWD, 0)), (-19.9, Command(Action.FWD, 0)),
     (21, Command(Action.RIGHT, 21)), (-21, Command(Action.LEFT, 21))],
)
def test_forward_when_within_20_degrees_else_pivot(degrees, expected):
    angle = math.radians(degrees)
    assert follower((3 * math.cos(angle), 3 * math.sin(angle))).step(Pose(0, 0, 0), 0.0) == expected


def test_forward_uses_the_configured_pwm():
    assert follower((3.0, 0.0), forward_pwm=150).step(Pose(0, 0, 0), 0.0) == Command(Action.FWD, 150)


def test_one_command_per_200_ms_step():
    f = follower((30.0, 0.0))
    times = [i * 0.05 for i in range(21)]  # 0 .. 1.0 s every 50 ms
    sent = [t for t in times if f.step(Pose(0, 0, 0), t) is not None]
    assert sent == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])


def test_a_late_step_restarts_the_cadence_from_then():
    f = follower((30.0, 0.0))
    assert f.step(Pose(0, 0, 0), 0.0) is not None
    assert f.step(Pose(0, 0, 0), 1.03) is not None
    assert f.step(Pose(0, 0, 0), 1.2) is None
    assert f.step(Pose(0, 0, 0), 1.23) is not None


def test_waypoint_within_30_cm_is_reached_and_the_next_one_is_aimed_at():
    f = follower((0.29, 0.0), (0.29, 3.0))
    assert f.step(Pose(0, 0, 0), 0.0) == Command(Action.RIGHT, 84)
    assert f.current_index == 1


def test_waypoint_farther_than_30_cm_is_not_yet_reached():
    f = follower((0.31, 0.0), (0.31, 3.0))
    assert f.step(Pose(0, 0, 0), 0.0) == Command(Action.FWD, 0)
    assert f.current_index == 0


def test_stop_once_at_the_last_waypoint_then_nothing():
    f = follower((1.0, 0.0), (2.0, 0.0))
    assert f.step(Pose(0.9, 0, 0), 0.0) == Command(Action.FWD, 0)
    assert not f.done
    assert f.step(Pose(1.95, 0.1, 0), 0.2) == Command(Action.STOP)
    assert f.done and f.remaining_m == 0.0 and f.current_index == 2
    assert f.step(Pose(1.95, 0.1, 0), 0.4) is None


def test_remaining_distance_counts_from_the_pose_along_the_rest_of_the_path():
    f = follower((0.0, 0.0), (3.0, 0.0), (3.0, 4.0))
    assert f.remaining_m == pytest.approx(7.0)
    f.step(Pose(0.1, 0, 0), 0.0)
    assert f.current_index == 1
    assert f.remaining_m == pytest.approx(2.9 + 4.0)


def test_a_running_pivot_is_not_restarted_every_step():
    f = follower((0.0, 3.0))
    assert f.step(Pose(0, 0, 0), 0.0) == Command(Action.RIGHT, 90)
    assert f.step(Pose(0, 0, math.radians(30)), 0.2) == Command(Action.HEARTBEAT)
    assert f.step(Pose(0, 0, math.radians(60)), 0.4) == Command(Action.HEARTBEAT)
    assert f.step(Pose(0, 0, math.radians(85)), 0.6) == Command(Action.FWD, 0)


def test_a_pivot_that_ended_short_is_sent_again_for_what_is_left():
    f = follower((0.0, 3.0))
    assert f.step(Pose(0, 0, 0), 0.0) == Command(Action.RIGHT, 90)
    assert f.step(Pose(0, 0, math.radians(50)), 0.2) == Command(Action.HEARTBEAT)
    assert f.step(Pose(0, 0, math.radians(50)), 0.4) == Command(Action.RIGHT, 40)


def test_a_new_bearing_during_a_pivot_sends_a_new_pivot():
    f = follower((0.0, 3.0))
    assert f.step(Pose(0, 0, 0), 0.0) == Command(Action.RIGHT, 90)
    f.set_path([(-3.0, 0.5)])  # replanned: at 170.5°, now 140.5° clockwise
    assert f.step(Pose(0, 0, math.radians(30)), 0.2) == Command(Action.RIGHT, 141)


def test_without_a_path_the_follower_is_done_and_sends_nothing():
    f = PathFollower()
    assert f.done and f.remaining_m == 0.0
    assert f.step(Pose(0, 0, 0), 0.0) is None


@pytest.mark.parametrize(
    ("points", "message"),
    [([], "at least one point"), ([(0.0, math.nan)], "point 0 must be finite"),
     ([(1.0, 2.0), (3.0,)], r"point 1 must be an \(x, y\) pair")],
)
def test_bad_paths_are_refused(points, message):
    with pytest.raises(ValueError, match=message):
        PathFollower().set_path(points)


@pytest.mark.parametrize(
    ("config", "message"),
    [({"step_s": 0}, "step_s must be a positive finite"), ({"reach_m": math.inf}, "reach_m"),
     ({"pivot_deg": 180}, "below 180"), ({"forward_pwm": 256}, "forward_pwm must be an integer 0..255")],
)
def test_bad_configs_are_refused(config, message):
    with pytest.raises(ValueError, match=message):
        FollowerConfig(**config)


def test_bad_pose_or_time_is_refused_and_the_follower_keeps_working():
    f = follower((3.0, 0.0))
    with pytest.raises(ValueError, match="finite pose and time"):
        f.step(Pose(math.nan, 0, 0), 0.0)
    assert f.step(Pose(0, 0, 0), 0.0) == Command(Action.FWD, 0)


def drive(f: PathFollower, pose: Pose, seconds: float) -> tuple[Pose, list[Command]]:
    """A simple robot obeying the commands: 0.4 m/s forward, pivots at 90°/s, 50 ms ticks."""
    sent, pivot_left, heading_sign, moving = [], 0.0, 0, False
    for tick in range(int(seconds / 0.05)):
        command = f.step(pose, tick * 0.05)
        if command is not None:
            sent.append(command)
            if command.action is Action.FWD:
                moving, pivot_left = True, 0.0
            elif command.action in (Action.LEFT, Action.RIGHT):
                moving, pivot_left = False, math.radians(command.arg)
                heading_sign = 1 if command.action is Action.RIGHT else -1
            elif command.action is Action.STOP:
                return pose, sent
        if pivot_left > 0:
            turn = min(pivot_left, math.radians(90) * 0.05)
            pivot_left -= turn
            pose = Pose(pose.x, pose.y, pose.theta + heading_sign * turn)
        elif moving:
            pose = pose.advanced(0.4 * 0.05)
    return pose, sent


def test_a_robot_following_a_planned_path_arrives_and_stops():
    blocked = np.zeros((20, 30), bool)
    blocked[5:20, 10] = True
    blocked[0:15, 20] = True
    cells = waypoints(astar(blocked, (18, 2), (2, 27)), blocked, smooth=True)
    points = [((c + 0.5) * 0.2, (r + 0.5) * 0.2) for r, c in cells]
    f = PathFollower()
    f.set_path(points)
    pose, sent = drive(f, Pose(points[0][0], points[0][1], 0.0), 120.0)
    assert sent[-1] == Command(Action.STOP) and f.done
    assert math.dist((pose.x, pose.y), points[-1]) <= 0.30
    pivots = [c for c in sent if c.action in (Action.LEFT, Action.RIGHT)]
    assert len(pivots) <= 3 * len(points)  # a few per turn, not one every 200 ms
