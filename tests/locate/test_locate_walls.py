"""Wall matching: side readings against the plan pull a drifted estimate back across the corridor."""

import math

import numpy as np

from rdbot.geometry import Pose
from rdbot.locate.walls import WallMatchConfig, WallMatcher
from rdbot.protocol.sensed import NO_ECHO_M

MPP = 0.01
# A corridor running along x, its walls' faces at y = 1.0 and y = 2.8 (1.8 m wide).
WALLS = np.zeros((400, 2000), dtype=bool)
WALLS[:100, :] = True
WALLS[280:, :] = True
CONFIG = WallMatchConfig(sensor_offset_m=0.2, gain=1.0)
MATCHER = WallMatcher(WALLS, MPP, CONFIG)


def _readings(true_y: float) -> tuple[float, float]:
    """What the rangers of a robot facing +x at `true_y` read (whole cm, in metres): left is -y, right +y."""
    left = (true_y - 1.0) - 0.2
    right = (2.8 - true_y) - 0.2
    return round(left * 100) / 100, round(right * 100) / 100


def test_the_plan_distance_is_measured_to_the_first_wall_pixel():
    assert math.isclose(MATCHER.distance(5.0, 1.9, -math.pi / 2), 0.90, abs_tol=0.011)
    assert math.isclose(MATCHER.distance(5.0, 1.9, math.pi / 2), 0.90, abs_tol=0.011)
    assert MATCHER.distance(5.0, 1.9, 0.0) is None  # nothing within reach down the corridor


def test_an_estimate_too_far_left_is_pulled_right_by_the_whole_error_at_full_gain():
    left, right = _readings(true_y=2.1)
    fix = MATCHER.correction(Pose(5.0, 1.7, 0.0), left, right)
    assert abs(fix.dx) < 1e-9
    assert math.isclose(1.7 + fix.dy, 2.1, abs_tol=0.02)


def test_the_correction_is_across_the_robot_whichever_way_it_faces():
    left, right = _readings(true_y=1.5)  # facing -x, the left ranger looks toward +y
    fix = MATCHER.correction(Pose(5.0, 1.9, math.pi), right, left)
    assert abs(fix.dx) < 1e-9
    assert math.isclose(1.9 + fix.dy, 1.5, abs_tol=0.02)


def test_one_wall_alone_corrects_when_it_is_where_the_plan_puts_it():
    left, _ = _readings(true_y=1.8)
    fix = MATCHER.correction(Pose(5.0, 1.9, 0.0), left, NO_ECHO_M)
    assert math.isclose(1.9 + fix.dy, 1.8, abs_tol=0.02)


def test_readings_that_match_no_corridor_of_the_plan_change_nothing():
    # A person beside the robot makes the corridor look 40 cm narrower than planned.
    left, right = _readings(true_y=1.9)
    assert MATCHER.correction(Pose(5.0, 1.9, 0.0), left, right - 0.40) is None
    assert MATCHER.correction(Pose(5.0, 1.9, 0.0), NO_ECHO_M, NO_ECHO_M) is None


def test_the_default_gain_takes_off_a_fraction_per_packet_and_converges():
    matcher = WallMatcher(WALLS, MPP, WallMatchConfig(sensor_offset_m=0.2))
    pose = Pose(5.0, 1.6, 0.0)
    left, right = _readings(true_y=1.9)
    first = matcher.correction(pose, left, right).dy
    assert 0 < first < 0.3 * 0.5
    for _ in range(40):
        pose = Pose(pose.x, pose.y + matcher.correction(pose, left, right).dy, 0.0)
    assert math.isclose(pose.y, 1.9, abs_tol=0.02)


def test_a_sideways_error_that_grows_while_driving_turns_the_estimate_toward_the_truth():
    left, right = _readings(true_y=2.0)  # the estimate is left of the truth: its heading is off to the left
    fix = MATCHER.correction(Pose(5.0, 1.8, 0.0), left, right, driven_m=0.02)
    assert fix.dtheta > 0  # clockwise, toward the truth
    assert MATCHER.correction(Pose(5.0, 1.8, 0.0), left, right, driven_m=0.0).dtheta == 0.0


def test_a_wall_ahead_corrects_the_distance_driven_within_the_estimates_uncertainty():
    walls = WALLS.copy()
    walls[:, 1500:] = True  # the corridor ends at x = 15 m
    matcher = WallMatcher(walls, MPP, WallMatchConfig(sensor_offset_m=0.2, along_gain=1.0))
    left, right = _readings(true_y=1.9)
    front = 15.0 - 14.0 - 0.2  # truly 1.0 m from the end wall, the estimate says 1.5 m
    fix = matcher.correction(Pose(13.5, 1.9, 0.0), left, right, front, along_tolerance_m=0.6)
    assert math.isclose(13.5 + fix.dx, 14.0, abs_tol=0.02)
    assert matcher.correction(Pose(13.5, 1.9, 0.0), left, right, front, along_tolerance_m=0.3).dx == 0.0
    nothing_aside = (NO_ECHO_M, NO_ECHO_M)
    assert matcher.correction(Pose(13.5, 1.9, 0.0), *nothing_aside, front, along_tolerance_m=0.6) is None


def test_a_wall_met_at_a_slant_is_no_cue():
    # Facing 25° across the corridor (turning into a crossing): the left ranger meets the wall at a
    # slant; a person there, 20 cm nearer than the wall, was taken for it and moved the estimate.
    pose = Pose(5.0, 1.9, math.radians(-25.0))
    slant = MATCHER.distance(pose.x, pose.y, pose.theta - math.pi / 2) - CONFIG.sensor_offset_m
    assert MATCHER.correction(pose, slant - 0.20, NO_ECHO_M) is None
    square = Pose(5.0, 1.9, math.radians(-3.0))  # nearly along the corridor: the wall still counts
    left, _ = _readings(true_y=1.8)
    assert MATCHER.correction(square, left, NO_ECHO_M) is not None


def test_the_squareness_test_marching_only_while_open_answers_as_all_three_rays_would():
    """`wallrays.square` stops at the first ray that settles it; the plain rule (three rays, then the
    spread) on the demo floor's walls at random poses and angles: walls met squarely, at a slant, none."""
    from rdbot.locate.wallrays import march, square
    from rdbot.sites import demo_site

    site = demo_site()
    walls, mpp = site.walls(), site.meters_per_pixel
    cone, tolerance, step, reach = math.radians(7.5), 0.08, 0.01, 2.82
    rng = np.random.default_rng(17)
    height, width = walls.shape
    answers = set()
    for _ in range(3000):
        x, y = rng.uniform(0, width * mpp), rng.uniform(0, height * mpp)
        angle = rng.uniform(-math.pi, math.pi)
        rays = [march(walls, mpp, x, y, math.cos(a), math.sin(a), step, reach)
                for a in (angle - cone, angle, angle + cone)]
        plain = -1.0 if min(rays) < 0 or max(rays) - min(rays) > tolerance else rays[1]
        assert square(walls, mpp, x, y, angle, cone, tolerance, step, reach) == plain
        answers.add("none" if min(rays) < 0 else "slant" if plain < 0 else "square")
    assert answers == {"none", "slant", "square"}
