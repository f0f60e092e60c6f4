"""Vision benchmark: `detect` on 640×480 frames, and the phone's round trip through POST /camera/frame.

    python bench/vision.py [--frames 200] [--posts 300]

- detect: median wall ms per frame and frames per CPU second, with one marker, three, and none,
  OpenCV held to one thread (the brain's budget is one core). Peers in the same run: OpenCV's
  bare `ArucoDetector.detectMarkers` on the same frames (what our corner refinement, cell check
  and IPPE poses add to it), and the simulator's geometric camera (`rdbot.sim.sensors.Camera.see`),
  the shortcut the frames replace.
- round trip: a real uvicorn on 127.0.0.1 serving the app; a child process (the other core)
  posts JPEG frames one at a time, as the phone page does; p50/p99 of post → answer, and the
  server's CPU per frame, hence what a 5 frames/s phone costs the brain (% of one core).
"""

from __future__ import annotations

import argparse
import http.client
import multiprocessing
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import uvicorn

import baseline
from rdbot.geometry import Detection
from rdbot.sim.floor import Floor
from rdbot.sim.noise import streams
from rdbot.sim.sensors import Camera, CameraParams
from rdbot.sites import demo_site
from rdbot.vision.aruco import _DETECTOR, detect
from rdbot.vision.camera import CameraModel
from rdbot.vision.frames import encode_frame
from rdbot.vision.render import Look, Placement, render
from rdbot.web.accounts import ScryptParams, open_accounts
from rdbot.web.app import create_app
from rdbot.web.service import MarkerInfo, RoomInfo, SiteMap, SubmitResult

CAMERA = CameraModel.pinhole(640, 480)
SCENES = {
    "1 marker": [Placement(29, 1.5, 5.0, 10.0)],
    "3 markers": [Placement(29, 2.0, -15, 0), Placement(24, 1.2, 0, 20), Placement(201, 2.6, 18, -10)],
    "0 markers": [],
}


def frames_of(placements: list[Placement], count: int) -> list[np.ndarray]:
    rng = np.random.default_rng(1)
    looks = [Look(gain=float(rng.uniform(0.8, 1.1)), noise=3, blur_px=0.6) for _ in range(count)]
    return [render(CAMERA, placements, 0.15, look=look, rng=rng) for look in looks]


def timed(call: Any, items: list[Any]) -> tuple[float, float]:
    """(median wall ms per call, calls per CPU second)."""
    walls = []
    cpu0 = time.process_time()
    for item in items:
        start = time.perf_counter()
        call(item)
        walls.append(time.perf_counter() - start)
    cpu = time.process_time() - cpu0
    return 1000 * statistics.median(walls), len(items) / cpu if cpu > 0 else float("inf")


def bench_detect(count: int) -> None:
    cv2.setNumThreads(1)
    print(f"detect, 640×480 frames, OpenCV {cv2.__version__} on one thread ({count} frames each):")
    print("  (wall ms is a median and suffers from a busy machine; CPU ms = CPU time / frames)")
    print(f"  {'frames':10} {'detect wall ms':>15} {'CPU ms':>7} {'frames/CPU s':>13}   "
          f"{'bare detectMarkers: wall ms':>27} {'CPU ms':>7}")
    for name, placements in SCENES.items():
        frames = frames_of(placements, count)
        ours, rate = timed(lambda f: detect(f, CAMERA, 0.15), frames)
        bare, bare_rate = timed(_DETECTOR.detectMarkers, frames)
        print(f"  {name:10} {ours:15.2f} {1000 / rate:7.2f} {rate:13.0f}   "
              f"{bare:27.2f} {1000 / bare_rate:7.2f}")
    site = demo_site()
    camera = Camera(CameraParams(), site.markers.values(), streams(0, ("camera",))["camera"])
    floor = Floor(site.walls(), site.meters_per_pixel)
    home = site.markers[site.kitchen_marker].pose
    people = np.zeros((0, 3))
    camera.see(floor, home.x, home.y, home.theta, people)  # compiled once
    geometric, rate = timed(lambda _: camera.see(floor, home.x, home.y, home.theta, people), [None] * count)
    print(f"  peer: the simulator's geometric camera, a frame at the kitchen marker: {geometric:.3f} ms, "
          f"{rate:.0f} frames/CPU s")


class MarkerService:
    """A RobotService that accepts every detection of its one marker (the web's cost alone)."""

    simulation = False

    def __init__(self) -> None:
        markers = [MarkerInfo(29, 5.0, 5.0, 0.0, "K")]
        rooms = [RoomInfo("F-024", 29)]
        self.site_map = SiteMap("bench", 0.1, np.zeros((100, 100), bool), markers, rooms, 29)

    async def detection(self, detection: Detection) -> SubmitResult:
        return SubmitResult(True, None, {"marker": detection.marker_id})

    def subscribe(self, listener: Any) -> Any:
        return lambda: None

    def snapshot(self) -> dict[str, Any]:
        return {}


def _client(port: int, token: str, body: bytes, posts: int, out: Any) -> None:
    connection = http.client.HTTPConnection("127.0.0.1", port)
    headers = {"Content-Type": "image/jpeg", "Authorization": f"Bearer {token}"}
    times = []
    for _ in range(posts + 20):
        start = time.perf_counter()
        connection.request("POST", "/camera/frame", body=body, headers=headers)
        answer = connection.getresponse()
        answer.read()
        assert answer.status == 200, answer.status
        times.append(time.perf_counter() - start)
    out.send(times[20:])  # the first 20 warm up


def bench_round_trip(posts: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        accounts = open_accounts(Path(folder), ["F-024"], ScryptParams(n=2**10, r=8, p=1))
        token = accounts.new_camera_token()
        app = create_app(MarkerService(), accounts)
        server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning"))
        thread = threading.Thread(target=server.run, daemon=True)
        thread.start()
        while not server.started:
            time.sleep(0.02)
        port = server.servers[0].sockets[0].getsockname()[1]
        body = encode_frame(frames_of(SCENES["1 marker"], 1)[0])
        receive, send = multiprocessing.Pipe(duplex=False)
        child = multiprocessing.Process(target=_client, args=(port, token, body, posts, send))
        cpu0 = time.process_time()
        child.start()
        times = receive.recv()
        cpu = time.process_time() - cpu0
        child.join()
        server.should_exit = True
        thread.join()
    ms = sorted(1000 * t for t in times)
    per_frame = cpu / (posts + 20)
    print(f"POST /camera/frame round trip, a {len(body) / 1024:.0f} KB JPEG with one marker, {posts} posts "
          f"one at a time: p50 {ms[len(ms) // 2]:.1f} ms, p99 {ms[int(0.99 * len(ms))]:.1f} ms")
    print(f"  the server's CPU per frame {1000 * per_frame:.1f} ms: a 5 frames/s phone costs the brain "
          f"{100 * 5 * per_frame:.1f} % of one core")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--posts", type=int, default=300)
    args = parser.parse_args()
    bench_detect(args.frames)
    bench_round_trip(args.posts)


if __name__ == "__main__":
    baseline.main_or_compare(main)
