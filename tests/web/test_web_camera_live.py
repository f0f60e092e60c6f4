"""Cameras against a live brain (real uvicorn, the simulated floor-f with its own camera blind):
the phone page in real Chromium, its camera a clip this test renders (frames are posted, the
marker's id shows, the robot's pose on the dashboard jumps to the marker's); and `rdbot camera
--brain-url` posting a folder of frames."""

from __future__ import annotations

import math
import re
import time

import cv2
import numpy as np
import pytest
from playwright.sync_api import Page, expect
from test_web_browser import PHONE, staff_logs_in

from conftest import CHROME_ARGS, CHROMIUM, FAST_KDF, LiveSim
from rdbot.cli import main
from rdbot.run.lockstep import SimOptions
from rdbot.sim.sensors import CameraParams
from rdbot.sim.world import WorldParams
from rdbot.sites import demo_site
from rdbot.vision import CameraModel
from rdbot.vision.render import Look, Placement, render
from rdbot.web.accounts import open_accounts

MARKER = 32  # F-032's door, 18 m from the kitchen where the robot stands


def write_clip(path, placement: Placement, frames: int = 10) -> None:
    """A y4m clip (what Chromium's fake camera plays, looping) of a marker, with a little noise."""
    camera = CameraModel.pinhole(640, 480)
    rng = np.random.default_rng(0)
    with path.open("wb") as out:
        out.write(b"YUV4MPEG2 W640 H480 F5:1 Ip A1:1 C420jpeg\n")
        for _ in range(frames):
            grey = render(camera, [placement], 0.15, look=Look(noise=2, blur_px=0.6), rng=rng)
            bgr = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
            out.write(b"FRAME\n" + cv2.cvtColor(bgr, cv2.COLOR_BGR2YUV_I420).tobytes())


@pytest.fixture
def blind_sim(tmp_path):
    """`rdbot sim` whose own (geometric) camera sees nothing: only the phone page recalibrates it;
    and the phone's camera token (drawn before the server reads the accounts)."""
    accounts = open_accounts(tmp_path, demo_site().rooms, FAST_KDF)
    token = accounts.new_camera_token()
    accounts.save()
    blind = WorldParams(camera=CameraParams(miss=1.0))
    with LiveSim(tmp_path, speed=1.0, options=SimOptions(seed=7, scripted=False, world=blind)) as running:
        yield running, token


def _pose(text: str) -> tuple[float, float]:
    x, y = re.findall(r"-?\d+\.\d+", text)[:2]
    return float(x), float(y)


def test_a_phone_pointed_at_a_marker_moves_the_robot_on_the_dashboard(browser_type, blind_sim, tmp_path,
                                                                      artifacts):
    live, token = blind_sim
    clip = tmp_path / "marker.y4m"
    write_clip(clip, Placement(MARKER, 1.3, -8.0, 10.0))
    browser = browser_type.launch(executable_path=CHROMIUM, args=[
        *CHROME_ARGS, "--use-fake-device-for-media-stream", "--use-fake-ui-for-media-stream",
        f"--use-file-for-fake-video-capture={clip}"])
    try:
        dashboard = browser.new_context(viewport={"width": 1280, "height": 900}).new_page()
        staff_logs_in(dashboard, live.url)
        marker = demo_site().markers[MARKER]
        start = _pose(dashboard.locator("#position").inner_text())
        assert math.dist(start, (marker.x, marker.y)) > 10

        phone: Page = browser.new_context(viewport=PHONE, device_scale_factor=2).new_page()
        phone.goto(f"{live.url}/camera?token={token}")
        seen = phone.locator(f'#markers li[data-id="{MARKER}"]')
        expect(seen).to_contain_text(f"#{MARKER}", timeout=30_000)
        expect(seen).to_contain_text("applied")
        expect(phone.locator("#link")).to_have_text("live")
        phone.screenshot(path=artifacts / "camera-01-phone-sees-marker.png")
        phone.locator("#lang").select_option("fr")
        expect(seen).to_contain_text("appliqué")
        phone.screenshot(path=artifacts / "camera-02-phone-french.png")

        deadline = time.monotonic() + 30
        while math.dist(_pose(dashboard.locator("#position").inner_text()), (marker.x, marker.y)) > 2.0:
            assert time.monotonic() < deadline, dashboard.locator("#position").inner_text()
            time.sleep(0.2)
        dashboard.screenshot(path=artifacts / "camera-03-dashboard-after-the-jump.png")
    finally:
        browser.close()


def test_rdbot_camera_posts_frames_to_the_brain(blind_sim, tmp_path, capsys):
    live, token = blind_sim
    camera = CameraModel.pinhole(1280, 960)  # frames larger than the phone's are sent 640 wide
    for k, placement in enumerate([Placement(77, 1.0)] + [Placement(MARKER, 1.5, 4.0)] * 8):
        cv2.imwrite(str(tmp_path / f"{k}.png"), render(camera, [placement], 0.15, look=Look(noise=2)))
    argv = ["camera", "--device", str(tmp_path), "--rate", "20", "--brain-url", live.url]
    assert main([*argv, "--camera-token", token]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("frame 0: #77 1.0") and "not in the site's registry" in lines[0]
    assert lines[1].startswith(f"frame 1: #{MARKER} 1.5") and lines[1].endswith("applied)")
    marker = demo_site().markers[MARKER]
    snapshot = live.sim.service.snapshot()
    assert math.dist((snapshot["x"], snapshot["y"]), (marker.x, marker.y)) < 2.0  # 8 sightings: converged
    assert main([*argv, "--camera-token", "guess"]) == 2
    assert "401 POST /camera/frame: log in as staff, or send the camera token" in capsys.readouterr().err
