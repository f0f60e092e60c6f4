"""A scenario whose camera renders frames records them as JPEG pictures with the markers found in them."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader
from record_proto import decoder

from rdbot.cli import main
from rdbot.record import topics as t
from rdbot.record.reader import read
from rdbot.record.recorder import SIM_IMAGE_S, Recorder
from rdbot.record.sinks import FileSink
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sim.frames import FrameCamera
from rdbot.sites import demo_site
from rdbot.vision.aruco import detect

RUN_S = 40.0  # from the kitchen out of its door: markers in sight, and none


@pytest.fixture(scope="module")
def pictured(tmp_path_factory: pytest.TempPathFactory):
    """A frames-mode run recorded to MCAP, with every frame's sightings noted outside the recorder."""
    folder = tmp_path_factory.mktemp("camera")
    sim = scenario.simulation(demo_site(), folder / "data", SimOptions(seed=3, orders=("F-032",),
                                                                       camera_frames=True))
    inner = FrameCamera.see
    seen: list[tuple[float, list[tuple[int, tuple[tuple[float, float], ...]]]]] = []

    def see(camera, *args):
        out = inner(camera, *args)
        seen.append((sim.world.now, [(s.marker_id, s.corners) for s in camera.last_sightings]))
        return out

    recorder = Recorder.for_simulation(sim)
    path = folder / "run.mcap"
    recorder.record_to(FileSink(path))
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(FrameCamera, "see", see)
        try:
            summary = scenario.run(sim, max_sim_s=RUN_S)
        finally:
            recorder.close()
            sim.close()
    assert recorder.failure is None
    return path, seen, summary


def test_the_camera_channels_are_there_with_their_schemas(pictured):
    path, _seen, _summary = pictured
    with path.open("rb") as file:
        summary = make_reader(file).get_summary()
    declared = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    assert set(declared) == set(t.topics(simulation=True, camera=True))
    assert declared[t.CAMERA_IMAGE].name == "foxglove.CompressedImage"
    assert declared[t.CAMERA_ANNOTATIONS].name == "foxglove.ImageAnnotations"
    assert declared[t.CAMERA_IMAGE].encoding == "protobuf"


def test_pictures_come_at_the_bounded_rate(pictured):
    path, seen, summary = pictured
    rec = read(path)
    assert len(seen) > 2 * summary["sim_s"] / SIM_IMAGE_S, "the camera takes frames faster than recorded"
    count = rec.count(t.CAMERA_IMAGE)
    assert rec.count(t.CAMERA_ANNOTATIONS) == count
    assert summary["sim_s"] / SIM_IMAGE_S - 2 <= count <= summary["sim_s"] / SIM_IMAGE_S + 1
    times = [e.log_time for e in rec.entries if e.topic == t.CAMERA_IMAGE]
    assert min(b - a for a, b in zip(times, times[1:], strict=False)) >= SIM_IMAGE_S * 1e9


def test_each_picture_is_the_frame_and_its_outlines_are_the_detections(pictured):
    path, seen, _summary = pictured
    rec = read(path)
    image = decoder("foxglove.CompressedImage", rec.topics[t.CAMERA_IMAGE].schema)
    notes = decoder("foxglove.ImageAnnotations", rec.topics[t.CAMERA_ANNOTATIONS].schema)
    pictures = [(e.log_time, image(e.data)) for e in rec.entries if e.topic == t.CAMERA_IMAGE]
    outlines = [notes(e.data) for e in rec.entries if e.topic == t.CAMERA_ANNOTATIONS]
    with_markers, marked, found = 0, 0, 0
    for (log_time, picture), annotation in zip(pictures, outlines, strict=True):
        assert picture.format == "jpeg" and picture.frame_id == "camera"
        frame = cv2.imdecode(np.frombuffer(picture.data, np.uint8), cv2.IMREAD_GRAYSCALE)
        assert frame.shape == (480, 640)
        taken = [sightings for when, sightings in seen if when <= log_time / 1e9 + 1e-9][-1]
        drawn = [tuple((p.x, p.y) for p in points.points) for points in annotation.points]
        assert drawn == [corners for _id, corners in taken], f"outlines at {log_time / 1e9:.2f} s"
        assert [text.text.split()[0] for text in annotation.texts] == [str(i) for i, _ in taken]
        if taken:  # the JPEG still shows what the detector found in the frame
            with_markers += 1
            again = {s.marker_id for s in detect(frame, None, demo_site().marker_side_m)}
            marked += len(taken)
            found += sum(i in again for i, _ in taken)
    assert with_markers >= 5, "the run saw markers"
    assert with_markers < len(pictures), "and moments with none"
    assert found >= 0.9 * marked, "the markers are still there in the JPEG pictures"


def test_the_camera_hangs_under_the_robot_in_tf(pictured):
    path, _seen, _summary = pictured
    rec = read(path)
    tf = decoder("foxglove.FrameTransforms", rec.topics[t.TF].schema)
    first = tf(next(e.data for e in rec.entries if e.topic == t.TF))
    assert [(f.parent_frame_id, f.child_frame_id) for f in first.transforms] == [("map", "base_link"),
                                                                                 ("base_link", "camera")]
    assert first.transforms[1].translation.z == pytest.approx(1.0)


def test_a_recording_without_frames_has_no_camera_channels(recorded, tmp_path: Path):
    assert t.CAMERA_IMAGE not in read(recorded.path).topics


def test_the_cli_records_pictures_at_the_rate_it_is_given(tmp_path: Path, capsys):
    path = tmp_path / "run.mcap"
    main(["scenario", "run", "--camera", "frames", "--orders", "F-032", "--max-sim-s", "8",
          "--record", str(path), "--record-camera-hz", "1"])
    assert 7 <= read(path).count(t.CAMERA_IMAGE) <= 9
    assert main(["scenario", "run", "--record", str(path), "--record-camera-hz", "0"]) == 2
    assert "--record-camera-hz must be a positive number" in capsys.readouterr().err
