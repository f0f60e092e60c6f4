"""The simulator's camera that takes pictures: frames rendered from the robot's pose, read by OpenCV,
and a whole delivery run on them, reported against the ground truth."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rdbot.cli import main
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sim.floor import Floor
from rdbot.sim.frames import FrameCamera
from rdbot.sim.noise import streams
from rdbot.sim.sensors import Camera, CameraParams
from rdbot.sites import demo_site


def _cameras():
    site = demo_site()
    markers = list(site.markers.values())
    return (site, FrameCamera(CameraParams(frames=True), markers, streams(1, ("camera",))["camera"]),
            Camera(CameraParams(miss=0.0), markers, streams(1, ("camera",))["camera"]))


def test_a_frame_at_the_kitchen_shows_its_marker_where_the_geometry_says():
    site, frames, geometric = _cameras()
    floor = Floor(site.walls(), site.meters_per_pixel)
    people = np.zeros((0, 3))
    home = site.markers[site.kitchen_marker].pose
    for turn in (0.0, math.radians(12), math.radians(-20)):
        pose = (home.x, home.y, home.theta + turn)
        (seen,) = frames.see(floor, *pose, people)
        (truth,) = [(r, b) for k, r, b in geometric.in_sight(floor, *pose, people)]
        assert seen.marker_id == site.kitchen_marker
        assert seen.range_m == pytest.approx(truth[0], abs=0.02)
        assert seen.bearing == pytest.approx(truth[1], abs=math.radians(1.0))
        assert seen.yaw == pytest.approx(-turn, abs=math.radians(8))  # turned by -turn as the camera sees it
    frame = frames.last_frame
    assert frame.shape == (480, 640) and frame[:50].mean() > frame[-50:].mean()  # ceiling lighter than floor
    assert frames.stats.as_dict()["detection_rate"] == 1.0


def test_a_frame_facing_a_bare_corridor_finds_nothing():
    site, frames, _ = _cameras()
    floor = Floor(site.walls(), site.meters_per_pixel)
    home = site.markers[site.kitchen_marker].pose
    assert frames.see(floor, home.x, home.y, home.theta + math.pi, np.zeros((0, 3))) == []
    assert frames.stats.false_ids == 0


def test_a_delivery_on_rendered_frames_and_its_report(tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["scenario", "run", "--orders", "F-024", "--camera", "frames", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "camera (frames):" in printed and "% detected" in printed and "sighting error" in printed
    report = json.loads(out.read_text())
    camera = report["camera"]
    assert camera["mode"] == "frames" and report["delivered"] == 1
    assert camera["detection_rate"] > 0.7 and camera["false_ids"] == 0
    assert camera["range_error_mean_m"] < 0.05 and camera["bearing_error_mean_deg"] < 1.5


def test_the_geometric_camera_reports_the_same_figures(tmp_path):
    sim = scenario.simulation(demo_site(), tmp_path, SimOptions(orders=("F-024",)))
    try:
        result = scenario.run(sim)
    finally:
        sim.close()
    camera = result["camera"]
    assert camera["mode"] == "geometric" and camera["frames"] > 0
    assert 0.85 < camera["detection_rate"] < 1.0  # CameraParams.miss: 5 % of the frames
    assert camera["range_error_mean_m"] < 0.1
