"""The real-time half of bench/scenario.py: (b) the brain's latency on a pty, (c) its CPU idle and driving.

What each figure means is bench/scenario.py's docstring; `realtime(samples)` prints (b) and (c).
"""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from collections import defaultdict
from dataclasses import replace
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

from rdbot.brain.core import BrainCore
from rdbot.protocol import Action, Command, Decoder, Event, Telemetry, pty_pair
from rdbot.run.nullmodem import NullModem
from rdbot.run.service import BrainService
from rdbot.sites import demo_site
from rdbot.store import Store


class Sink:
    """A link to nowhere: the brain-alone peer's commands go here."""

    def write(self, data: bytes) -> None:
        """Forget `data`."""

    def read(self) -> bytes:
        """Nothing ever arrives."""
        return b""

    def close(self) -> None:
        """Nothing to release."""



# ---- (b), (c) real time -------------------------------------------------------------------------

_HZ = os.sysconf("SC_CLK_TCK")
STAFF = {"user": "infirmier", "pass": "soins123"}


def _cpu_s(pid: int) -> float:
    """utime + stime of process `pid`, seconds (/proc/PID/stat fields 14 and 15)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _HZ


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class _Brain:
    """`rdbot brain --no-supervisor` as a process of its own, and a staff client of its API."""

    def __init__(self, serial_path: str, folder: Path, *, virtual_base: bool = False) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.port = _free_port()
        self.data = folder / "data"
        self.log = folder / "brain.log"
        argv = [sys.executable, "-m", "rdbot", "brain", "--serial", serial_path, "--port", str(self.port),
                "--data", str(self.data), "--no-supervisor", *(["--virtual-base"] if virtual_base else [])]
        self.process = subprocess.Popen(argv, stdout=self.log.open("w"), stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 120
        while "brain ready" not in self.log.read_text():
            if self.process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the brain did not start:\n{self.log.read_text()}")
            time.sleep(0.1)
        self.token = self.call("POST", "/auth?role=staff", form=STAFF)["token"]

    @property
    def pid(self) -> int:
        return self.process.pid

    def call(self, method: str, path: str, *, form: dict[str, str] | None = None,
             body: dict[str, Any] | None = None) -> dict[str, Any]:
        headers = {"Authorization": f"Bearer {self.token}"} if getattr(self, "token", None) else {}
        data = None
        if form is not None:
            data = urllib.parse.urlencode(form).encode()
            headers["Content-Type"] = "application/x-www-form-urlencoded"
        if body is not None:
            data = json.dumps(body).encode()
            headers["Content-Type"] = "application/json"
        request = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data, headers, method=method)
        with urllib.request.urlopen(request, timeout=10) as answer:
            return dict(json.loads(answer.read()))

    def loaded(self) -> None:
        """Press "Loaded" as the nurse's dashboard does."""
        with connect(f"ws://127.0.0.1:{self.port}/ws?token={self.token}") as ws:
            ws.send(json.dumps({"action": "kitchen_loaded"}))
            while json.loads(ws.recv(timeout=10))["action"] not in ("ack", "error"):
                pass

    def state(self) -> str:
        return str(self.call("GET", "/status")["state"])

    def close(self) -> None:
        self.process.send_signal(signal.SIGINT)
        try:
            self.process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


class _FakeBase:
    """This process as the base: telemetry at 20 Hz on a pty master, commands decoded as they arrive."""

    def __init__(self) -> None:
        self.link, self.path = pty_pair()
        self._decoder: Decoder[Command] = Decoder(Command)
        self.packet = Telemetry(200, 200, 200, 200, 0, 0, 0, 0, 100)
        self._next = time.perf_counter()

    def run(self, seconds: float, until: Any = None) -> list[tuple[float, Command]]:
        """Send telemetry for `seconds` (or until `until(command)`); the commands heard, timestamped."""
        heard: list[tuple[float, Command]] = []
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            now = time.perf_counter()
            if now >= self._next:
                self.link.write(self.packet.to_bytes())
                self._next = max(self._next + 0.05, now)
            readable, _, _ = select.select([self.link.fileno()], [], [], max(0.0, self._next - now))
            if readable:
                at = time.perf_counter()
                for command in self._decoder.feed(self.link.read()):
                    heard.append((at, command))
                    if until is not None and until(command):
                        return heard
        return heard

    def send_now(self, packet: Telemetry) -> float:
        """Send `packet` at once (it becomes the packet repeated at 20 Hz); when its last byte was written."""
        self.packet = packet
        self.link.write(packet.to_bytes())
        self._next = time.perf_counter() + 0.05
        return time.perf_counter()


def _percentiles(values: list[float]) -> tuple[float, float, float]:
    ordered = sorted(values)
    pick = lambda q: ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]  # noqa: E731
    return pick(0.5), pick(0.99), ordered[-1]


def _row(name: str, values_ms: list[float], target: str) -> str:
    p50, p99, worst = _percentiles(values_ms)
    return f"    {name:<46} {len(values_ms):5d} {p50:8.2f} {p99:8.2f} {worst:8.2f}   {target}"


def battery_latency(base: _FakeBase, samples: int) -> list[float]:
    """Milliseconds from a battery packet's last byte to the LCD_MSG it causes, `samples` times."""
    latencies = []
    low = True
    for _ in range(samples):
        wanted = Command(Action.LCD_MSG, 7 if low else 4)
        sent = base.send_now(replace(base.packet, battery=15 if low else 90))
        heard = base.run(2.0, until=lambda command, wanted=wanted: command == wanted)
        if heard and heard[-1][1] == wanted:
            latencies.append(1000 * (heard[-1][0] - sent))
        low = not low
        base.run(0.2)
    return latencies


def obstacle_latency(brain: _Brain, base: _FakeBase, samples: int) -> tuple[list[float], dict[str, int]]:
    """While driving: ms from an obstacle packet (front 15 cm, event 1) to the brain's next command."""
    brain.call("POST", "/orders", body={"room": "F-032", "id": "bench-drive"})
    base.run(1.0)
    brain.call("GET", "/aruco?id=29")  # the camera sees the kitchen marker: the robot is at the kitchen
    base.run(1.0)
    base.packet = replace(base.packet, button=1)  # the tray is on
    base.run(1.0)
    brain.loaded()
    base.run(2.0)
    if brain.state() != "GOING_TO_ROOM":
        raise RuntimeError(f"the brain did not set off for the room: {brain.state()}")
    latencies, kinds = [], defaultdict(int)
    for _ in range(samples):
        sent = base.send_now(replace(base.packet, front=15, event=int(Event.OBSTACLE)))
        heard = base.run(1.0, until=lambda command: True)
        if heard:
            latencies.append(1000 * (heard[0][0] - sent))
            kinds[heard[0][1].action.name] += 1
        base.run(0.3)
        base.send_now(replace(base.packet, front=200, event=0))
        base.run(1.0)
    return latencies, kinds


_ECHO = """
import select, sys
from rdbot.protocol import SerialLink
link = SerialLink.open(sys.argv[1])
print("ready", flush=True)
while True:
    select.select([link.fileno()], [], [])
    link.write(link.read())
"""


def echo_latency(samples: int) -> list[float]:
    """Peer: ms for a 12-byte packet to come back from a Python process echoing on the same kind of pty."""
    link, path = pty_pair()
    echo = subprocess.Popen([sys.executable, "-c", _ECHO, path], stdout=subprocess.PIPE, text=True)
    try:
        assert echo.stdout is not None and echo.stdout.readline().strip() == "ready"
        packet = Telemetry(200, 200, 200, 200, 0, 0, 0, 0, 100).to_bytes()
        latencies = []
        for _ in range(samples):
            got = b""
            link.write(packet)
            sent = time.perf_counter()
            while len(got) < len(packet):
                select.select([link.fileno()], [], [], 1.0)
                got += link.read()
            latencies.append(1000 * (time.perf_counter() - sent))
            time.sleep(0.01)
    finally:
        echo.kill()
        echo.wait()
        link.close()
    return latencies


def tick_latency(samples: int, folder: Path) -> list[float]:
    """Peer: ms of BrainService.tick itself (core + store commit) for the same battery packets, in-process."""
    site = demo_site()
    store = Store(folder / "tick.sqlite")
    service = BrainService(site, BrainCore(site), store, Sink(), time.monotonic, simulation=False)
    packet = Telemetry(200, 200, 200, 200, 0, 0, 0, 0, 100)
    service.tick(packet.to_bytes())
    latencies = []
    for n in range(samples):
        packet = replace(packet, battery=15 if n % 2 == 0 else 90)
        began = time.perf_counter()
        service.tick(packet.to_bytes())
        latencies.append(1000 * (time.perf_counter() - began))
        time.sleep(0.01)
    store.close()
    return latencies


def idle_and_latency(samples: int, folder: Path) -> tuple[float, list[str]]:
    base = _FakeBase()
    brain = _Brain(base.path, folder / "fake-base")
    try:
        base.run(3.0)
        cpu0, wall0 = _cpu_s(brain.pid), time.perf_counter()
        base.run(10.0)
        idle = (_cpu_s(brain.pid) - cpu0) / (time.perf_counter() - wall0)
        battery = battery_latency(base, samples)
        obstacle, kinds = obstacle_latency(brain, base, max(10, samples // 8))
    finally:
        brain.close()
        base.link.close()
    rows = [_row("battery packet -> LCD_MSG (same tick)", battery, "target p99 <= 5 ms"),
            _row("peer: the same tick in-process (core+store)", tick_latency(samples, folder), ""),
            _row("peer: 12 bytes echoed by a Python process", echo_latency(samples), ""),
            _row("obstacle packet -> STOP (same tick)", obstacle, "target p99 <= 5 ms")]
    kinds_text = ", ".join(f"{k} {n}" for k, n in sorted(kinds.items()))
    rows.append(f"      first command after an obstacle: {kinds_text}")
    return idle, rows


def driving_cpu(folder: Path, seconds: float) -> float:
    """The brain's CPU share while the robot drives to F-032 (`rdbot base` on a null-modem)."""
    data = folder / "driving" / "data"
    made = subprocess.run([sys.executable, "-m", "rdbot", "users", "--data", str(data), "camera-token"],
                          capture_output=True, text=True, check=True)
    token = made.stdout.strip().split()[-1]
    with NullModem() as cable:
        brain = _Brain(cable.paths[0], folder / "driving")
        base = subprocess.Popen([sys.executable, "-m", "rdbot", "base", "--serial", cable.paths[1],
                                 "--brain-url", f"http://127.0.0.1:{brain.port}", "--camera-token", token],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            brain.call("POST", "/orders", body={"room": "F-032", "id": "bench-cpu"})
            deadline = time.monotonic() + 120
            while brain.call("GET", "/status")["button"] != 1 or brain.state() != "WAITING_LOADING":
                if time.monotonic() > deadline:
                    raise RuntimeError("the virtual base never got loaded at the kitchen")
                time.sleep(0.25)
            brain.loaded()
            time.sleep(1.0)
            cpu0, wall0 = _cpu_s(brain.pid), time.perf_counter()
            time.sleep(seconds)
            share = (_cpu_s(brain.pid) - cpu0) / (time.perf_counter() - wall0)
            if brain.state() != "GOING_TO_ROOM":
                print(f"    (note: the robot was {brain.state()} at the end of the window)")
        finally:
            base.send_signal(signal.SIGINT)
            base.wait(timeout=15)
            brain.close()
    return share


def realtime(samples: int) -> None:
    with tempfile.TemporaryDirectory(prefix="rdbot-bench-rt-") as tmp:
        folder = Path(tmp)
        idle, rows = idle_and_latency(samples, folder)
        driving = driving_cpu(folder, 20.0)
    print("(b) real time: `rdbot brain` process on a pty, this process as the base (telemetry 20 Hz)")
    print(f"    {'latency, ms':<46} {'n':>5} {'p50':>8} {'p99':>8} {'max':>8}")
    print("\n".join(rows))
    print("(c) the brain process's CPU (utime+stime / wall)")
    print(f"    idle, MISSION_IDLE, telemetry 20 Hz            {100 * idle:6.1f} %  of one core")
    print(f"    driving to F-032 (`rdbot base`, null-modem)    {100 * driving:6.1f} %  of one core")


