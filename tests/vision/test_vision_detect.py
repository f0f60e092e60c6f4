"""`detect` on rendered frames: accuracy at known poses, nothing from marker-free frames, and the
conventions checked end to end against the brain's own `solve_pose`."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from clutter import KINDS, clutter

from rdbot.geometry import Pose
from rdbot.locate.markers import sighted_heading, sighted_position
from rdbot.sites import demo_site
from rdbot.vision import CameraError, CameraModel, detect
from rdbot.vision.render import Look, Placement, render, render_corners, wall_marker
from rdbot.vision.sighting import sighting_json, to_detection, to_detections

SIDE = 0.15
CAMERA = CameraModel.pinhole(640, 480)


def _random_view(rng: np.random.Generator) -> tuple[Placement, Look]:
    placement = Placement(int(rng.integers(0, 250)), float(rng.uniform(0.4, 3.0)),
                          float(rng.uniform(-25, 25)), float(rng.uniform(-45, 45)))
    look = Look(gain=float(rng.uniform(0.6, 1.2)), offset=float(rng.uniform(-20, 20)),
                gradient=float(rng.uniform(0, 0.3)), blur_px=float(rng.uniform(0, 1.2)),
                noise=float(rng.uniform(0, 6)))
    return placement, look


def test_range_bearing_and_yaw_at_known_poses():
    rng = np.random.default_rng(13)
    count, range_ok, bearing_ok, yaw_ok = 200, 0, 0, 0
    for _ in range(count):
        truth, look = _random_view(rng)
        seen = [s for s in detect(render(CAMERA, [truth], SIDE, look=look, rng=rng), CAMERA, SIDE)
                if s.marker_id == truth.marker_id]
        if not seen:
            continue  # a miss counts against every rate
        (sighting,) = seen
        range_ok += abs(sighting.range_m - truth.range_m) <= 0.04 * truth.range_m + 0.02
        bearing_ok += abs(sighting.bearing_deg - truth.bearing_deg) <= 1.5
        yaw_ok += abs(sighting.yaw_deg - truth.yaw_deg) <= 8
    assert range_ok >= 0.95 * count and bearing_ok >= 0.95 * count, (range_ok, bearing_ok)
    assert yaw_ok >= 0.90 * count, yaw_ok


def test_a_turned_marker_sign_and_its_other_solution():
    sighting, = detect(render(CAMERA, [Placement(5, 1.0, 10.0, 30.0)], SIDE), CAMERA, SIDE)
    assert sighting.yaw_deg == pytest.approx(30.0, abs=4)
    assert sighting.bearing_deg == pytest.approx(10.0, abs=0.5)
    assert sighting.range_m == pytest.approx(1.0, abs=0.02)
    assert sighting.other_yaw_deg < 10  # IPPE's second pose: the turn mirrored about the sight line
    assert sighting.reprojection_px < 0.5


def test_three_markers_nearest_first_in_colour_and_grey():
    placements = [Placement(29, 2.0, -15, 0), Placement(201, 1.2, 0, 20), Placement(42, 2.6, 18, -10)]
    grey = render(CAMERA, placements, SIDE, look=Look(noise=2, blur_px=0.6))
    colour = np.dstack([grey, grey, grey])
    for frame in (grey, colour):
        assert [s.marker_id for s in detect(frame, None, SIDE)] == [201, 29, 42]


def test_range_scales_with_the_printed_side():
    frame = render(CAMERA, [Placement(7, 1.5)], SIDE)
    (small,) = detect(frame, CAMERA, SIDE)
    (large,) = detect(frame, CAMERA, 2 * SIDE)
    assert large.range_m == pytest.approx(2 * small.range_m, rel=1e-6)


def test_a_calibrated_camera_scales_with_the_frame_and_refuses_another_shape():
    big = CameraModel.pinhole(1280, 960)
    frame = render(CAMERA, [Placement(7, 1.5, 8)], SIDE)
    (sighting,) = detect(frame, big, SIDE)
    assert sighting.range_m == pytest.approx(1.5, abs=0.03)
    with pytest.raises(CameraError, match=r"frame 640×480 has another shape than the camera's .* 1280×720"):
        detect(frame, CameraModel.pinhole(1280, 720), SIDE)
    with pytest.raises(ValueError, match="marker_side_m: expected the printed square's side"):
        detect(frame, CAMERA, 0.0)


def test_no_registry_id_in_200_marker_free_frames():
    registry = set(demo_site().markers)
    decoded = {}
    for seed in range(200):
        kind = KINDS[seed % len(KINDS)]
        for sighting in detect(clutter(kind, seed), None, SIDE):
            decoded.setdefault(kind, []).append(sighting.marker_id)
    assert not registry & {i for ids in decoded.values() for i in ids}, decoded


def test_a_sighting_recalibrates_the_brain_to_the_true_pose():
    """Map geometry → rendered frame → detect → Detection → the brain's own solver: the robot's pose
    (`wall_marker` places the marker from the map alone, never through `Placement`)."""
    site = demo_site()
    marker = site.markers[29]
    rng = np.random.default_rng(3)
    headings_ok = 0
    for _ in range(20):
        range_m, bearing = rng.uniform(0.6, 2.5), math.radians(rng.uniform(-20, 20))
        sight = marker.facing + math.pi + rng.uniform(-0.5, 0.5)  # robot → marker, seen from a side
        heading = sight - bearing
        robot = Pose(marker.x - range_m * math.cos(sight), marker.y - range_m * math.sin(sight), heading)
        square = wall_marker(robot.x, robot.y, robot.theta, marker.x, marker.y, marker.facing, SIDE)
        frame = render_corners(CAMERA, [(29, square)])
        (sighting,) = detect(frame, CAMERA, SIDE)
        detection = to_detection(sighting)
        x, y = sighted_position(detection, marker, robot.theta)  # the brain's heading, the camera's sight
        assert math.hypot(x - robot.x, y - robot.y) < 0.02 + 0.04 * range_m
        errors = [abs(math.degrees(math.remainder(sighted_heading(d, marker) - robot.theta, math.tau)))
                  for d in (detection, replace(detection, yaw=math.radians(sighting.other_yaw_deg)))]
        assert min(errors) < 8  # the camera's yaw alone, or IPPE's other solution
        headings_ok += errors[0] < 8
    assert headings_ok >= 18


def test_unknown_ids_are_reported_and_ignored():
    frame = render(CAMERA, [Placement(29, 1.0, -10), Placement(77, 1.5, 12)], SIDE)
    applied, unknown = to_detections(detect(frame, CAMERA, SIDE), demo_site().markers)
    assert [(s.marker_id, d.marker_id) for s, d in applied] == [(29, 29)]
    assert [s.marker_id for s in unknown] == [77]
    detection = applied[0][1]
    assert detection.bearing == pytest.approx(math.radians(applied[0][0].bearing_deg))
    answer = sighting_json(unknown[0], applied=False)
    assert answer["id"] == 77 and answer["applied"] is False and len(answer["corners"]) == 4
    assert set(answer) >= {"range_m", "bearing_deg", "yaw_deg", "reprojection_px"}


def test_nothing_in_an_empty_frame():
    assert detect(np.zeros((480, 640), np.uint8), None, SIDE) == []
    assert detect(np.full((480, 640, 3), 255, np.uint8), None, SIDE) == []
