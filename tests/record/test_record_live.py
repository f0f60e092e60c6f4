"""The live view: `rdbot sim --foxglove` and `rdbot brain --foxglove` answer a Foxglove WebSocket client.

A plain `websockets` client speaks the SDK's subprotocol (foxglove.sdk.v1): the server's
`serverInfo`, then `advertise` with every channel and its schema; subscribing makes the binary
message-data frames (opcode 1, subscription id, log time, payload) stream. The brain's test is
the real rig - supervised brain, null-modem, virtual base - recording too; its recording replays.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

from rdbot.record import topics as t
from rdbot.record.reader import read
from rdbot.record.replay import describe, replay
from rdbot.run.nullmodem import NullModem
from rdbot.sites import demo_site

SUBPROTOCOL = "foxglove.sdk.v1"
WAIT_S = 120.0
MESSAGE_DATA = 0x01


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _wait_for(log: Path, pattern: str, proc: subprocess.Popen[Any]) -> re.Match[str]:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        found = re.search(pattern, log.read_text())
        if found:
            return found
        assert proc.poll() is None, log.read_text()
        time.sleep(0.2)
    raise AssertionError(f"no {pattern!r} in {log}:\n{log.read_text()}")


def _stop(*procs: subprocess.Popen[Any]) -> None:
    for proc in procs:
        proc.send_signal(signal.SIGTERM)
    for proc in procs:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _watch(url: str, wanted: set[str], least: int = 3) -> tuple[dict[str, Any], dict[str, dict[str, Any]],
                                                                 dict[str, list[bytes]]]:
    """Handshake, subscribe to every channel; (serverInfo, channels by topic, payloads of `wanted`)."""
    with connect(url, subprotocols=[SUBPROTOCOL], open_timeout=10) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        info = json.loads(ws.recv(timeout=10))
        assert info["op"] == "serverInfo"
        channels: dict[str, dict[str, Any]] = {}
        while not wanted <= set(channels):
            message = json.loads(ws.recv(timeout=10))
            if message["op"] == "advertise":
                channels |= {c["topic"]: c for c in message["channels"]}
        by_id = {c["id"]: c["topic"] for c in channels.values()}
        ws.send(json.dumps({"op": "subscribe",
                            "subscriptions": [{"id": cid, "channelId": cid} for cid in by_id]}))
        got: dict[str, list[bytes]] = {topic: [] for topic in wanted}
        deadline = time.monotonic() + WAIT_S
        while any(len(v) < least for v in got.values()) and time.monotonic() < deadline:
            frame = ws.recv(timeout=10)
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                _op, sub, _log_time = struct.unpack_from("<BIQ", frame)
                if by_id[sub] in got:
                    got[by_id[sub]].append(frame[13:])
    return info, channels, got


def test_the_simulation_streams_every_channel_to_a_foxglove_client(tmp_path: Path):
    log = tmp_path / "sim.out"
    sim = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "sim", "--port", "0", "--foxglove", "0",
         "--data", str(tmp_path / "d"), "--demo", "F-030", "--speed", "4"],
        stdout=log.open("w"), stderr=subprocess.STDOUT)
    try:
        found = _wait_for(log, r"Foxglove live view: (ws://127\.0\.0\.1:(\d+)) \(this machine only", sim)
        wanted = {t.TICK, t.WIRE_TELEMETRY, t.WIRE_COMMAND, t.TF, t.SIM_TRUTH, t.WALLS, t.STATUS}
        info, channels, got = _watch(found.group(1), wanted)
    finally:
        _stop(sim)
    assert info["name"] == "R.D floor-f"
    assert set(channels) == set(t.topics(simulation=True))
    assert channels[t.TF]["schemaName"] == "foxglove.FrameTransforms"
    assert channels[t.TF]["encoding"] == "protobuf"
    assert channels[t.TICK]["encoding"] == "json"
    assert all(len(payloads) >= 3 for payloads in got.values())
    ticks = [json.loads(p) for p in got[t.TICK]]
    assert all(b["now"] < a["now"] for b, a in zip(ticks, ticks[1:], strict=False))


def test_the_brain_streams_live_and_records_a_recording_that_replays(tmp_path: Path):
    port, fox = _free_port(), _free_port()
    data, folder = tmp_path / "data", tmp_path / "rec"
    token = subprocess.run([sys.executable, "-m", "rdbot", "users", "--data", str(data), "camera-token"],
                           capture_output=True, text=True, check=True).stdout.strip().split()[-1]
    modem = NullModem().start()
    brain_a, base_b = modem.paths
    brain_log, base_log = tmp_path / "brain.out", tmp_path / "base.out"
    brain = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "brain", "--site", "floor-f", "--serial", brain_a,
         "--port", str(port), "--data", str(data), "--virtual-base",
         "--record", str(folder), "--foxglove", str(fox)],
        stdout=brain_log.open("w"), stderr=subprocess.STDOUT, env={**os.environ, "NOTIFY_SOCKET": ""})
    base = subprocess.Popen(
        [sys.executable, "-m", "rdbot", "base", "--site", "floor-f", "--serial", base_b,
         "--brain-url", f"http://127.0.0.1:{port}", f"--camera-token={token}", "--speed", "2"],
        stdout=base_log.open("w"), stderr=subprocess.STDOUT)
    try:
        _wait_for(brain_log, r"brain ready", brain)
        said = _wait_for(brain_log, rf"Foxglove live view: ws://127\.0\.0\.1:{fox} \(this machine", brain)
        wanted = {t.TICK, t.WIRE_TELEMETRY, t.WIRE_COMMAND, t.TF}
        _info, channels, got = _watch(f"ws://127.0.0.1:{fox}", wanted, least=20)  # 4 s of pictures
    finally:
        _stop(base, brain)
        modem.close()
    assert said and set(channels) == set(t.topics(simulation=False))
    assert all(len(payloads) >= 3 for payloads in got.values())
    files = sorted(folder.glob("rdbot-*.mcap"))
    assert len(files) == 1, brain_log.read_text()
    recording = read(files[0])  # cut by the supervisor's SIGKILL: whole up to the last second's flush
    assert recording.metadata[t.METADATA]["clock"] == "wall"
    assert recording.count(t.WIRE_TELEMETRY) > 0 and recording.count(t.WIRE_COMMAND) > 0
    result = replay(recording, demo_site())
    assert result.identical and result.ticks > 10, describe(result)
