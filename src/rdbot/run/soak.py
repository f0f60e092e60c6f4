"""`rdbot scenario soak`: the real-time stack under a seeded schedule of faults, its invariants checked.

The stack is the one of docs/running.md, processes and all: `rdbot brain` (the supervisor and its
worker, `--virtual-base`), `rdbot base` at `speed`, and between them a null-modem relayed in this
process (`rdbot.run.nullmodem`), which is where the line is pulled, noise injected, and the wire
watched. The ward (`rdbot.run.soakward`) orders, loads and types codes through the brain's API and
socket. The faults come from `rdbot.run.soakplan`, the invariants from `rdbot.run.soakcheck`, the
summary's lines from `rdbot.run.soakreport`; this module only runs processes, applies each fault
when due, samples the worker's memory, and, once the faults are over and the open orders have
ended, reads the store and prints the summary.
Everything (the store, each process's output) is kept in the soak's folder.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import datetime
from pathlib import Path
from typing import IO, Any

from rdbot.run.soakcheck import (
    Invariant,
    LineWatch,
    Violation,
    check_audit,
    check_collisions,
    check_memory,
    check_orders,
    check_reconnects,
)
from rdbot.run.soakplan import DASHBOARDS, Fault, FaultKind, noise, plan, rooms
from rdbot.run.soakreport import format_summary

STARTUP_S = 600.0  # the first brain worker to serve, on a loaded machine (imports, numba)
RECONNECT_LIMIT_S = 300.0  # a dropped dashboard greeted again: a restart may take its 120 s start-up, twice
_READY = re.compile(r"brain ready \(pid (\d+)\)")


@dataclass(frozen=True, slots=True)
class SoakOptions:
    """What `rdbot scenario soak` was asked."""

    minutes: float
    kill_every_s: float
    seed: int = 0
    speed: float = 2.0
    site: str = "floor-f"
    folder: Path | None = None  # the store and the logs (None: a temporary folder)
    max_rss_mb: float = 512.0
    drain_s: float = 900.0  # after the faults, how long the open orders may take to end


class _Output(threading.Thread):
    """A child's stdout, copied to a log file line by line, each line also given to `on_line`."""

    def __init__(self, pipe: IO[str], log: Path, on_line: Callable[[str], None]) -> None:
        super().__init__(daemon=True, name=f"soak-{log.stem}")
        self._pipe, self._log, self._on_line = pipe, log, on_line
        self.start()

    def run(self) -> None:
        with self._log.open("w") as out:
            for line in self._pipe:
                out.write(line)
                out.flush()
                self._on_line(line.rstrip("\n"))


class WireTap:
    """The null-modem's taps: commands the base received, telemetry it sent, for the `LineWatch`."""

    def __init__(self, clock: Callable[[], float]) -> None:
        from rdbot.protocol import Command, Decoder
        from rdbot.protocol.sensed import TelemetryEdge

        self._clock = clock
        self._commands = Decoder(Command, latch=True)  # as the base reads (the seed form refused after 0xAC)
        self._edge = TelemetryEdge()
        self.watch = LineWatch()

    def delivered(self, end: int, data: bytes) -> None:
        """Bytes written into `end` (1: the base's input, noise included): a valid command re-arms."""
        if end == 1 and self._commands.feed(data):
            self.watch.command(self._clock())

    def sent(self, end: int, data: bytes) -> None:
        """Bytes `end` wrote (1: the base's telemetry, read whether or not the line passes it)."""
        if end != 1:
            return
        for sensed in self._edge.feed(data, time.monotonic()):
            self.watch.telemetry(round(sensed.delta * 100), round(math.degrees(sensed.turn)), self._clock())


class Stack:
    """The null-modem, `rdbot brain` (supervised) and `rdbot base`, their output logged in `folder`."""

    def __init__(self, options: SoakOptions, folder: Path, clock: Callable[[], float]) -> None:
        from rdbot.run.nullmodem import NullModem

        self._clock = clock
        self.folder = folder
        data = folder / "data"
        made = subprocess.run([sys.executable, "-m", "rdbot", "users", "--data", str(data), "camera-token"],
                              capture_output=True, text=True, check=True)
        token = made.stdout.strip().split()[-1]
        self.wire = WireTap(clock)
        self.modem = NullModem(sent=self.wire.sent, delivered=self.wire.delivered).start()
        self.port = _free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.worker: int | None = None
        self.ready_at = 0.0  # when the serving worker said ready (seconds into the soak)
        self.readies = 0
        self.collisions: list[tuple[float, str]] = []
        self.memory: list[tuple[float, int, float]] = []  # (seconds into the soak, worker pid, RSS MB)
        self._closing = threading.Event()
        brain_end, base_end = self.modem.paths
        rdbot = [sys.executable, "-m", "rdbot"]
        self.brain = subprocess.Popen(
            [*rdbot, "brain", "--site", options.site, "--serial", brain_end, "--port", str(self.port),
             "--data", str(data), "--virtual-base"],
            stdout=subprocess.PIPE, stderr=(folder / "brain.err").open("w"), text=True,
        )
        self.base = subprocess.Popen(
            [*rdbot, "base", "--site", options.site, "--serial", base_end, "--brain-url", self.url,
             "--camera-token", token, "--speed", str(options.speed), "--seed", str(options.seed)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )
        assert self.brain.stdout is not None and self.base.stdout is not None
        _Output(self.brain.stdout, folder / "brain.out", self._brain_said)
        _Output(self.base.stdout, folder / "base.out", self._base_said)
        threading.Thread(target=self._sample, name="soak-memory", daemon=True).start()

    def _sample(self) -> None:
        """The serving worker's resident memory, once a second."""
        while not self._closing.wait(1.0):
            sample = self.worker_rss_mb()
            if sample is not None:
                self.memory.append((self._clock(), *sample))

    def _brain_said(self, line: str) -> None:
        ready = _READY.search(line)
        if ready:
            self.worker, self.ready_at = int(ready[1]), self._clock()
            self.readies += 1

    def _base_said(self, line: str) -> None:
        if line.startswith("collision at"):
            self.collisions.append((self._clock(), line))

    def wait_ready(self, seconds: float) -> None:
        """Until the first worker serves; RuntimeError with the logs if it does not."""
        deadline = time.monotonic() + seconds
        while self.worker is None:
            if time.monotonic() > deadline or self.brain.poll() is not None or self.base.poll() is not None:
                raise RuntimeError(f"the stack did not start\n{self.logs()}")
            time.sleep(0.2)

    def alive(self) -> bool:
        """Both processes run (the supervisor restarts the worker; these two must never stop)."""
        return self.brain.poll() is None and self.base.poll() is None

    def _serving(self) -> tuple[int, str] | None:
        """The serving worker's pid and /proc status, if it is still the supervisor's child."""
        pid = self.worker
        if pid is None:
            return None
        try:
            status = Path(f"/proc/{pid}/status").read_text()
        except OSError:
            return None
        parent = re.search(r"^PPid:\s+(\d+)", status, re.MULTILINE)
        return (pid, status) if parent and int(parent[1]) == self.brain.pid else None

    def kill_worker(self, served_s: float) -> bool:
        """kill -9 the brain worker if it has served `served_s`; False if none has (one is starting)."""
        serving = self._serving()
        if serving is None or self._clock() - self.ready_at < served_s:
            return False
        self.worker = None
        try:
            os.kill(serving[0], signal.SIGKILL)
        except ProcessLookupError:
            return False
        return True

    def worker_rss_mb(self) -> tuple[int, float] | None:
        """The serving worker's pid and resident memory (MB), from /proc."""
        serving = self._serving()
        found = re.search(r"^VmRSS:\s+(\d+) kB", serving[1], re.MULTILINE) if serving else None
        return (serving[0], int(found[1]) / 1024) if serving and found else None

    def logs(self) -> str:
        """The tail of each process's output."""
        parts = []
        for name in ("brain.out", "brain.err", "base.out"):
            path = self.folder / name
            text = path.read_text()[-3000:] if path.exists() else ""
            parts.append(f"--- {name}\n{text}")
        return "\n".join(parts)

    def close(self) -> None:
        """Stop both processes (SIGTERM, then SIGKILL) and the null-modem."""
        self._closing.set()
        for proc in (self.base, self.brain):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in (self.base, self.brain):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        self.modem.close()


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class _Faults:
    """Applies each fault when due; one that cannot be applied yet waits.

    A kill waits for a worker that has served a third of `kill_every_s` (on a loaded machine a
    restart can take as long as the period: the successor must get some work done).
    """

    def __init__(self, options: SoakOptions, stack: Stack, ward: Any, dashboards: Any,
                 say: Callable[[str], None], room_names: list[str]) -> None:
        from rdbot.run.soakward import Api, staff_login

        self._options, self._stack, self._ward = options, stack, ward
        self._dashboards, self._say = dashboards, say
        self._charge_nurse = Api(stack.url, staff_login)
        self._rooms = rooms(options.seed, room_names, "charge nurse")
        self._cut_until: float | None = None
        self.injected: Counter[str] = Counter()
        self.dropped = 0

    def apply(self, fault: Fault, now: float) -> bool:
        """Apply `fault`; False when it must wait."""
        from rdbot.run.soakward import DOWN

        kind = fault.kind
        if kind is FaultKind.KILL and not self._stack.kill_worker(self._options.kill_every_s / 3):
            return False
        if kind is FaultKind.CUT:
            if self._cut_until is not None:
                return False
            self._stack.modem.cut = True
            self._cut_until = now + fault.duration_s
        elif kind is FaultKind.NOISE:
            self._stack.modem.inject(fault.end, noise(self._options.seed, fault))
        elif kind is FaultKind.CLIENTS:
            dropped = self._dashboards.drop(fault.size, fault.duration_s)
            if not dropped:
                return False
            self.dropped += dropped
        elif kind is FaultKind.FLOOD:
            try:
                self._flood(fault.size)
            except DOWN:
                return False
        self.injected[kind] += 1
        self._say(f"{now:7.1f} s  {fault.describe()}")
        return True

    def tick(self, now: float) -> None:
        """Plug the line back in when its cut is over."""
        if self._cut_until is not None and now >= self._cut_until:
            self._stack.modem.cut = False
            self._cut_until = None

    def _flood(self, cancels: int) -> None:
        """Order until the brain refuses (queue full), then cancel `cancels` of the queued orders."""
        nurse, room = self._charge_nurse, next(self._rooms)
        for _ in range(20):
            if not self._ward.order(room, nurse):
                break
        status, answer = nurse.as_me("GET", "/status")
        queued = [o["id"] for o in answer.get("queue") or ()] if status == 200 else []
        for order_id in queued[-cancels:]:
            nurse.as_me("DELETE", f"/orders/{order_id}")


def run_soak(site: Any, options: SoakOptions, say: Callable[[str], None] = print,
             json_path: Path | None = None) -> int:
    """Run the soak; print what happens and the summary (and write it to `json_path`); 0 if all held."""
    faults = plan(options.seed, options.minutes, options.kill_every_s)
    with tempfile.TemporaryDirectory(prefix="rdbot-soak-") as tmp:
        folder = options.folder or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        figures, violations = _soak(site, options, faults, folder, say)
    say(format_summary(figures, violations))
    if json_path is not None:
        report = {**figures, "violations": [{**asdict(v), "invariant": str(v.invariant)} for v in violations]}
        json_path.write_text(json.dumps(report, indent=2) + "\n")
    return 0 if not violations else 1


def _soak(site: Any, options: SoakOptions, faults: list[Fault], folder: Path,
          say: Callable[[str], None]) -> tuple[dict[str, Any], list[Violation]]:
    from rdbot.run.soakward import Dashboards, Ward

    start = time.monotonic()

    def clock() -> float:
        return time.monotonic() - start

    stack = Stack(options, folder, clock)
    try:
        stack.wait_ready(STARTUP_S)
        start, wall_start = time.monotonic(), time.time()
        say(f"soak: {options.minutes:g} min at {options.speed:g}x, seed {options.seed}, a kill -9 every "
            f"~{options.kill_every_s:g} s, {len(faults)} faults planned; logs and store in {folder}")
        ward = Ward(stack.url, site, rooms(options.seed, list(site.rooms)), options.seed,
                    lambda text: say(f"{clock():7.1f} s  {text}"))
        ward.start()
        dashboards = Dashboards(stack.url, DASHBOARDS, clock)
        applier = _Faults(options, stack, ward, dashboards, say, list(site.rooms))
        waiting: list[Fault] = []
        while (now := clock()) < options.minutes * 60.0 and stack.alive():
            while faults and faults[0].at_s <= now:
                waiting.append(faults.pop(0))
            waiting = [f for f in waiting if not applier.apply(f, now)]
            applier.tick(now)
            time.sleep(0.1)
        applier.tick(float("inf"))
        ward.draining = True
        drained = _drain(ward, stack, options.drain_s, clock)
        say(f"{clock():7.1f} s  faults over; open orders {'ended' if drained else 'did not all end'}")
        ward.stop()
        dashboards.close()
        finished_s = clock()
        alive = stack.alive()
    finally:
        stack.close()
    orders, audit = _read_store(folder / "data" / "rdbot.sqlite", wall_start)
    violations = [
        *check_orders(orders, audit, ward.placed, finished_s), *check_audit(audit),
        *stack.wire.watch.violations, *check_collisions(stack.collisions),
        *check_memory(stack.memory, options.max_rss_mb),
        *check_reconnects(dashboards.drops, RECONNECT_LIMIT_S, finished_s),
    ]
    if not alive:
        died = f"a process of the stack died\n{stack.logs()}"
        violations.append(Violation(finished_s, Invariant.STACK, died))
    statuses = Counter(str(o["status"]) for o in orders)
    watch = stack.wire.watch
    greeted = [after for _, after in dashboards.drops if after is not None]
    figures = {
        "minutes": options.minutes, "seed": options.seed, "speed": options.speed,
        "kill_every_s": options.kill_every_s, "took_s": round(finished_s, 1),
        "faults": {str(kind): applier.injected[kind] for kind in FaultKind},
        "dashboards_dropped": applier.dropped,
        "orders": {"placed": len(ward.placed), "refused": ward.refused, "codes_typed": ward.typed,
                   **{status: statuses[status] for status in ("delivered", "cancelled", "failed")},
                   "open": sum(statuses[s] for s in ("queued", "active", "loaded"))},
        "line": {"silences": watch.losses, "limit_s": watch.limit_s, "latest_stop_s": watch.latest_stop_s},
        "brain": {"workers": stack.readies, "sampled": len({pid for _, pid, _ in stack.memory}),
                  "rss_peak_mb": round(max((mb for *_, mb in stack.memory), default=0.0), 1),
                  "rss_limit_mb": options.max_rss_mb},
        "reconnects": {"made": len(greeted), "tried": len(dashboards.drops),
                       "slowest_s": round(max(greeted, default=0.0), 1), "refused": dict(dashboards.refused)},
        "collisions": len(stack.collisions),
        "audit_rows": len(audit),
    }
    return figures, violations


def _drain(ward: Any, stack: Stack, seconds: float, clock: Callable[[], float]) -> bool:
    """Wait until the robot is idle with no order open, as the ward last saw it."""
    since = time.monotonic()
    while time.monotonic() - since < seconds and stack.alive():
        last = ward.last
        if (ward.last_at > since + 1.0 and last.get("state") == "MISSION_IDLE" and not last.get("order")
                and not last.get("queue")):
            return True
        time.sleep(0.5)
    return False


def _read_store(path: Path, wall_start: float) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The orders and the audit rows, each row's `at_s` in seconds into the soak."""
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        db.row_factory = sqlite3.Row
        orders = [dict(r) for r in db.execute("SELECT id, status, reason FROM orders ORDER BY seq")]
        audit = [dict(r) for r in db.execute(
            "SELECT seq, id, event, order_id, detail, recorded_at FROM audit ORDER BY seq")]
    for row in audit:
        row["at_s"] = datetime.fromisoformat(row["recorded_at"]).timestamp() - wall_start
    return orders, audit
