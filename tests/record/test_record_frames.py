"""A real brain that records (`rdbot brain --record DIR`, supervised, null modem, virtual base) keeps the
frames a phone posts to POST /camera/frame: the JPEG bytes as received, the detector's outlines,
at most `--record-camera-hz` pictures a second; a simulation's recorder does so on its clock."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
from fastapi.testclient import TestClient
from record_proto import decoder
from test_record_live import _free_port, _stop, _wait_for

from rdbot.record import topics as t
from rdbot.record.reader import read
from rdbot.record.recorder import Recorder
from rdbot.record.sinks import FileSink
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.run.nullmodem import NullModem
from rdbot.sites import demo_site
from rdbot.vision import CameraModel
from rdbot.vision.frames import encode_frame
from rdbot.vision.render import Look, Placement, render
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app

MARKER = 32  # F-032's door, in floor-f's registry
HZ = 2.0
CAMERA = CameraModel.pinhole(640, 480)


def _frames(count: int) -> list[bytes]:
    """`count` different JPEG frames of the marker, as a phone would send them."""
    rng = np.random.default_rng(5)
    return [encode_frame(render(CAMERA, [Placement(MARKER, 1.2 + 0.05 * i, 3.0, 0.0)], 0.15,
                                look=Look(noise=2, blur_px=0.5), rng=rng), "JPEG") for i in range(count)]


def _post(url: str, body: bytes) -> tuple[int, int, dict]:
    """(wall ns before, wall ns after, the answer) of one posted frame."""
    request = urllib.request.Request(url, data=body, headers={"Content-Type": "image/jpeg"}, method="POST")
    sent = time.time_ns()
    with urllib.request.urlopen(request, timeout=60) as answer:
        body = json.loads(answer.read())
    return sent, time.time_ns(), body


@pytest.fixture(scope="module")
def posted(tmp_path_factory: pytest.TempPathFactory):
    """A recording brain sent 12 frames back to back, then 2 more after a pause; (recording, posts)."""
    tmp = tmp_path_factory.mktemp("frames")
    port, data, folder = _free_port(), tmp / "data", tmp / "rec"
    token = subprocess.run([sys.executable, "-m", "rdbot", "users", "--data", str(data), "camera-token"],
                           capture_output=True, text=True, check=True).stdout.strip().split()[-1]
    modem = NullModem().start()
    brain_a, base_b = modem.paths
    brain_log, base_log = tmp / "brain.out", tmp / "base.out"
    brain = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "brain", "--site", "floor-f", "--serial", brain_a,
         "--port", str(port), "--data", str(data), "--virtual-base", "--record", str(folder),
         "--record-camera-hz", str(HZ)],
        stdout=brain_log.open("w"), stderr=subprocess.STDOUT)
    base = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "base", "--site", "floor-f", "--serial", base_b,
         "--brain-url", f"http://127.0.0.1:{port}", f"--camera-token={token}"],
        stdout=base_log.open("w"), stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}/camera/frame?token={token}"
    try:
        _wait_for(brain_log, r"brain ready", brain)
        frames = _frames(14)
        posts = [(frame, *_post(url, frame)) for frame in frames[:12]]
        time.sleep(1.0 / HZ + 0.1)
        posts += [(frame, *_post(url, frame)) for frame in frames[12:]]
        time.sleep(1.5)  # the current file closes its chunk every second
    finally:
        _stop(base, brain)
        modem.close()
    files = sorted(folder.glob("rdbot-*.mcap"))
    assert len(files) == 1, brain_log.read_text()
    return files[0], posts


def test_the_camera_channels_are_there_with_their_schemas(posted):
    path, _posts = posted
    rec = read(path)  # read with the mcap reader; cut by the supervisor's SIGKILL, so no summary
    assert set(rec.topics) == set(t.topics(simulation=False, camera=True))
    assert rec.topics[t.CAMERA_IMAGE].schema_name == "foxglove.CompressedImage"
    assert rec.topics[t.CAMERA_ANNOTATIONS].schema_name == "foxglove.ImageAnnotations"
    assert rec.topics[t.CAMERA_IMAGE].schema_encoding == "protobuf"


def test_each_picture_is_a_posted_frame_as_sent_with_its_detections(posted):
    path, posts = posted
    rec = read(path)
    image = decoder("foxglove.CompressedImage", rec.topics[t.CAMERA_IMAGE].schema)
    notes = decoder("foxglove.ImageAnnotations", rec.topics[t.CAMERA_ANNOTATIONS].schema)
    pictures = [(e.log_time, image(e.data)) for e in rec.entries if e.topic == t.CAMERA_IMAGE]
    outlines = [notes(e.data) for e in rec.entries if e.topic == t.CAMERA_ANNOTATIONS]
    by_bytes = {frame: (sent, answered, answer) for frame, sent, answered, answer in posts}
    assert pictures and pictures[0][1].data == posts[0][0], "the first frame posted is recorded"
    for (log_time, picture), annotation in zip(pictures, outlines, strict=True):
        assert picture.format == "jpeg" and picture.frame_id == "camera"
        sent, answered, answer = by_bytes[picture.data]  # the bytes as posted, not re-encoded
        assert sent <= log_time <= answered
        (marker,) = answer["markers"]
        assert marker["id"] == MARKER and marker["applied"]
        (outline,) = annotation.points
        corners = [pytest.approx(c, abs=0.051) for c in marker["corners"]]  # answered to 0.1 px
        assert [[p.x, p.y] for p in outline.points] == corners
        assert annotation.texts[0].text.split()[0] == str(MARKER)


def test_frames_beyond_the_rate_are_not_recorded(posted):
    path, posts = posted
    rec = read(path)
    image = decoder("foxglove.CompressedImage", rec.topics[t.CAMERA_IMAGE].schema)
    times = [e.log_time for e in rec.entries if e.topic == t.CAMERA_IMAGE]
    kept = {image(e.data).data for e in rec.entries if e.topic == t.CAMERA_IMAGE}
    assert rec.count(t.CAMERA_ANNOTATIONS) == len(times)
    assert 2 <= len(times) < len(posts), "the pause lets a second one in; the burst is thinned"
    assert min(b - a for a, b in zip(times, times[1:], strict=False)) >= 1e9 / HZ
    for frame, sent, answered, _answer in posts:  # a frame left out came within 1/HZ of a kept one
        if frame not in kept:
            assert any(at <= answered and sent < at + 1e9 / HZ for at in times), "a frame dropped though due"


def test_a_simulation_records_the_frames_posted_to_it_on_its_clock(tmp_path):
    """`rdbot sim --record`'s recorder, the app's real route: two frames at one simulated instant are
    one picture; a simulated second later the next one is recorded."""
    sim = scenario.simulation(demo_site(), tmp_path / "data", SimOptions(seed=1))
    accounts = open_accounts(tmp_path, demo_site().rooms)
    token = accounts.new_camera_token()
    recorder = Recorder.for_simulation(sim)
    recorder.camera_rate(HZ)
    recorder.record_to(FileSink(tmp_path / "run.mcap"))
    frames = _frames(3)
    try:
        with TestClient(create_app(sim.service, accounts, allowed_hosts=["testserver"])) as client:
            def post(frame: bytes) -> None:
                answer = client.post(f"/camera/frame?token={token}", content=frame,
                                     headers={"Content-Type": "image/jpeg"})
                assert answer.json()["markers"][0]["id"] == MARKER

            post(frames[0])
            post(frames[1])  # the same simulated instant: not recorded
            sim.run_for(1.0 / HZ)
            post(frames[2])
    finally:
        recorder.close()
        sim.close()
    assert recorder.failure is None
    rec = read(tmp_path / "run.mcap")
    image = decoder("foxglove.CompressedImage", rec.topics[t.CAMERA_IMAGE].schema)
    assert [image(e.data).data for e in rec.entries if e.topic == t.CAMERA_IMAGE] == [frames[0], frames[2]]
    assert rec.count(t.CAMERA_ANNOTATIONS) == 2
