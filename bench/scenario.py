"""Full-stack benchmark: the lock-step real-time factor, and the real-time brain's latency and CPU.

Run: `python bench/scenario.py [--seed 1] [--samples 200] [--skip-realtime] [--step event|fixed]`.

(a) Lock-step, one core, simulated seconds per CPU second of this process (process_time, so
    other load on a shared machine does not count), on the standard scenario: floor-f, one
    robot, six pedestrians, three deliveries (F-032, F-024, F-041), seed fixed. Peers in the
    same run: world + base + link + shell with the brain replaced by a replay of the commands it
    sent (what the brain costs is the difference), and the brain alone (BrainService with its
    store) fed the telemetry, detections and requests it received. Then a cProfile of the full
    run: own time by area and the top functions.
(b) Real time: `rdbot brain --no-supervisor` as its own process on a pseudo-terminal; this
    process plays the base, sending telemetry at 20 Hz. "The command it causes" is a command the
    brain sends in the same tick as the packet that causes it, with no wait for a navigation step:
    a battery reading below 20 % at rest puts the mission in NEEDS_CHARGE and sends LCD_MSG 7
    ("Batterie faible"), one at or above 80 % ends it with LCD_MSG 4; each is persisted to the
    store before it is sent, as every state change is. Latency = from the moment the packet's last
    byte is written into the pty until the command's last byte is read back (p50, p99; target
    p99 <= 5 ms). Peers: the same tick timed in-process (what the brain itself costs), and a
    Python process that only echoes bytes on a pty (what the pty and two processes cost).
    The obstacle event (1) causes a STOP in the same tick (the base has already stopped; the
    brain makes it stay so), with no store write before it: measured too, while the brain drives.
(c) The brain's CPU use (utime + stime of its process, /proc/PID/stat) idle (MISSION_IDLE,
    telemetry at 20 Hz, no dashboard) and while driving (a delivery with `rdbot base` on a
    null-modem, the robot on its way to the room).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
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
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.run.nullmodem import NullModem
from rdbot.run.service import BrainService
from rdbot.sites import demo_site
from rdbot.store import Store

ORDERS = ("F-032", "F-024", "F-041")
_STEPPING = "event"  # --step
PEOPLE = 6

# ---- (a) lock-step ------------------------------------------------------------------------------


class _Sink:
    """A link to nowhere: the brain-alone peer's commands go here."""

    def write(self, data: bytes) -> None:
        """Forget `data`."""

    def read(self) -> bytes:
        """Nothing ever arrives."""
        return b""

    def close(self) -> None:
        """Nothing to release."""


def _options(seed: int) -> SimOptions:
    return SimOptions(seed=seed, people=PEOPLE, orders=ORDERS, stepping=_STEPPING)


def full_stack(seed: int, folder: Path) -> tuple[dict[str, Any], float, list[tuple]]:
    """Run the standard scenario; its summary, CPU seconds, and every brain tick's inputs and commands."""
    sim = scenario.simulation(demo_site(), folder / "full", _options(seed))
    ticks: list[tuple] = []
    real_tick = sim.service.tick

    def recording_tick(telemetry=b"", detections=(), requests=()):
        out = real_tick(telemetry, detections, requests)
        ticks.append((sim.now, bytes(telemetry), tuple(detections), tuple(requests), out.command))
        return out

    sim.service.tick = recording_tick  # type: ignore[method-assign]  # a bench's tap, not production
    began = time.process_time()
    result = scenario.run(sim)
    cpu = time.process_time() - began
    sim.close()
    return result, cpu, ticks


def without_brain(seed: int, folder: Path, ticks: list[tuple], sim_s: float) -> float:
    """CPU seconds of world + base + link + shell for `sim_s`, the brain replaced by its recorded commands."""
    sim = Simulation(demo_site(), folder / "replay.sqlite", _options(seed))
    commands = iter([(t[0], t[4]) for t in ticks if t[4]])
    pending = next(commands, None)

    def replay(telemetry=b"", detections=(), requests=()):
        nonlocal pending
        while pending is not None and pending[0] <= sim.now:
            sim.brain_link.write(pending[1])
            pending = next(commands, None)

    sim.service.tick = replay  # type: ignore[method-assign]
    began = time.process_time()
    sim.run_for(sim_s)
    cpu = time.process_time() - began
    sim.close()
    return cpu


def brain_alone(folder: Path, ticks: list[tuple]) -> float:
    """CPU seconds of a fresh BrainService (core + store) fed the recorded ticks at their times."""
    site = demo_site()
    store = Store(folder / "brain.sqlite")
    clock = [0.0]
    service = BrainService(site, BrainCore(site), store, _Sink(), lambda: clock[0], simulation=True)
    began = time.process_time()
    for now, telemetry, detections, requests, _command in ticks:
        clock[0] = now
        service.tick(telemetry, detections, requests)
    cpu = time.process_time() - began
    store.close()
    return cpu


def _area(filename: str) -> str:
    marker = f"{os.sep}rdbot{os.sep}"
    if marker in filename:
        parts = filename.split(marker, 1)[1].split(os.sep)
        return "rdbot." + parts[0].removesuffix(".py") if len(parts) > 1 else "rdbot"
    if "sqlite" in filename:
        return "sqlite3"
    if "numpy" in filename:
        return "numpy"
    return "builtins and other" if filename.startswith("~") or "<" in filename else "python stdlib/other"


def profile(seed: int, folder: Path) -> str:
    """The full scenario under cProfile: own time by area, then the top functions."""
    sim = scenario.simulation(demo_site(), folder / "profiled", _options(seed))
    profiler = cProfile.Profile()
    profiler.enable()
    scenario.run(sim)
    profiler.disable()
    sim.close()
    stats = pstats.Stats(profiler)
    by_area: dict[str, float] = defaultdict(float)
    rows = []
    for (filename, line, name), (_cc, calls, own, cumulative, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        by_area[_area(filename)] += own
        rows.append((own, cumulative, calls, f"{_area(filename)}:{Path(filename).name}:{line}({name})"))
    total = sum(by_area.values())
    lines = ["  own time by area:"]
    lines += [f"    {area:<28} {100 * own / total:5.1f} %"
              for area, own in sorted(by_area.items(), key=lambda item: -item[1]) if own / total >= 0.005]
    lines.append("  top 15 functions by own time (own s, cumulative s, calls):")
    lines += [f"    {own:7.2f} {cum:7.2f} {calls:9d}  {where}"
              for own, cum, calls, where in sorted(rows, reverse=True)[:15]]
    return "\n".join(lines)


def lockstep(seed: int) -> None:
    with tempfile.TemporaryDirectory(prefix="rdbot-bench-") as tmp:
        folder = Path(tmp)
        result, full_cpu, ticks = full_stack(seed, folder)
        sim_s = float(result["sim_s"])
        replay_cpu = without_brain(seed, folder, ticks, sim_s)
        brain_cpu = brain_alone(folder, ticks)
        print(f"(a) lock-step, floor-f, seed {seed}, {PEOPLE} people, orders {', '.join(ORDERS)}: "
              f"{result['delivered']} delivered, {result['failed']} failed, "
              f"{result['collisions']} collisions, {sim_s:.0f} s simulated, {len(ticks)} brain ticks")
        print("    simulated seconds per CPU second (one core)           rtf     CPU s")
        for name, cpu in (("full stack (world+base+link+brain+store)", full_cpu),
                          ("peer: world+base+link+shell, brain replayed", replay_cpu),
                          ("peer: brain alone (core+store), recorded input", brain_cpu)):
            print(f"    {name:<52} {sim_s / cpu:7.0f}x {cpu:7.2f}")
        print("    target: full stack >= 200x on one core")
        print("    cProfile of the full stack:")
        print(profile(seed, folder))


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
    service = BrainService(site, BrainCore(site), store, _Sink(), time.monotonic, simulation=False)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=1, help="the lock-step scenario's seed (default 1)")
    parser.add_argument("--samples", type=int, default=200, help="latency samples (default 200)")
    parser.add_argument("--skip-lockstep", action="store_true", help="only the real-time part")
    parser.add_argument("--skip-realtime", action="store_true", help="only the lock-step part")
    parser.add_argument("--step", choices=("event", "fixed"), default="event",
                        help="the lock-step runner's stepping (default %(default)s)")
    args = parser.parse_args()
    global _STEPPING
    _STEPPING = args.step
    if not args.skip_lockstep:
        lockstep(args.seed)
    if not args.skip_realtime:
        realtime(args.samples)


if __name__ == "__main__":
    main()
