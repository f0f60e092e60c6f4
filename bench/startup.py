"""Start-up benchmark: `rdbot sim` and `rdbot brain` to a served dashboard, cold and warm; the brain's RSS.

Run: python bench/startup.py [--runs 3] [--baseline /work/baseline-2179e89] [--only sim|brain].
Each start is a real process (`python -m rdbot ...` of the tree under test, PYTHONPATH=TREE/src),
timed in wall seconds from its launch to the first `200` from `GET /health` and to the moment it
printed its dashboard URL, and the CPU seconds it and its children had used when it served (the
figure to compare across machines and loads). "cold" is a first start: an empty numba cache
(NUMBA_CACHE_DIR pointing at a new folder) and a new data folder; Python's own .pyc files are
kept, as an installed package has them: each tree's are written once, by a start of each command
before the measured ones, into a folder of the run's own (PYTHONPYCACHEPREFIX; an environment's
PYTHONDONTWRITEBYTECODE is dropped), so neither tree compiles its sources in a measured start
(`--no-keep-pyc`: as the environment has it). "warm" is the next start on the same folders, the
cache completed in between by a short lock-step delivery with the tree's own code, so that every
kernel is cached for both trees alike.

The brain is `rdbot brain --virtual-base` on one end of a null modem, with its supervisor, as a
user runs it; once it serves, `rdbot base` is started on the other end and the brain worker's
resident memory (VmRSS; VmHWM, its peak) is read idle (telemetry flowing, 5 s) and while driving
(an order sent, the robot on its way, 8 s). `rdbot sim`'s is read as it serves and 10 s later.
With `--baseline TREE` the same is measured for that tree in the same run, interleaved, and the
warm ratios printed. Wall times feel the machine's load: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import os
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from rdbot.run.apicall import api_call

HERE = Path(__file__).resolve().parent.parent
STAFF = {"user": "infirmier", "pass": "soins123"}
URL = re.compile(r"https?://127\.0\.0\.1:\d+/")
LIMIT_S = 600.0
SIM_RUNNING_S = 10.0
CALL_S = 30.0  # a hang guard for each API call of the drive (a loaded machine answers slowly), not a timing


@dataclass
class Start:
    """One start: seconds to a served /health and to the printed URL (None: never printed), and the
    CPU seconds the started process and its children had used by then."""

    served_s: float
    url_s: float | None
    cpu_s: float = 0.0
    rss_mb: dict[str, float] = field(default_factory=dict)


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of `pid`, its finished children and its live descendants."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        children = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return 0.0
    own = sum(int(x) for x in fields[11:15]) / os.sysconf("SC_CLK_TCK")
    return own + sum(_cpu_s(int(child)) for child in children)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


_PYCACHE: dict[Path, Path] = {}  # tree -> the folder its .pyc files are kept in (--keep-pyc)


def _env(tree: Path, cache: Path) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "NUMBA_CACHE_DIR": str(cache)}
    if tree in _PYCACHE:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(_PYCACHE[tree])
    return env


def _time_start(proc: subprocess.Popen, port: int, out: Path, began: float) -> Start:
    """Poll /health and the process's output until it serves; the two times from `began`."""
    url_s = None
    deadline = began + LIMIT_S
    while time.monotonic() < deadline:
        if url_s is None and URL.search(out.read_text()):
            url_s = time.monotonic() - began
        try:
            status, _ = api_call(f"http://127.0.0.1:{port}", "GET", "/health", timeout=5)
            if status != 200:
                raise ConnectionError(f"/health answered {status}")
            served, cpu = time.monotonic() - began, _cpu_s(proc.pid)
            while url_s is None and time.monotonic() < began + served + 10 and proc.poll() is None:
                if URL.search(out.read_text()):
                    url_s = time.monotonic() - began  # printed after it served (or between two looks)
                time.sleep(0.02)
            return Start(served, url_s, cpu)
        except OSError:  # not serving yet (refused, reset, timed out, or not 200)
            pass
        if proc.poll() is not None:
            raise RuntimeError(f"exited with {proc.returncode}:\n{out.read_text()[-2000:]}")
        time.sleep(0.02)
    raise RuntimeError(f"no /health within {LIMIT_S:.0f} s:\n{out.read_text()[-2000:]}")


def _stop(*procs: subprocess.Popen) -> None:
    for proc in procs:
        proc.terminate()
    for proc in procs:
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _memory(pid: int) -> tuple[float, float]:
    """VmRSS and VmHWM of `pid` in MB."""
    lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    fields = dict(line.split(":", 1) for line in lines if ":" in line)
    return int(fields["VmRSS"].split()[0]) / 1024, int(fields["VmHWM"].split()[0]) / 1024


def start_sim(tree: Path, cache: Path, work: Path, data: Path, *, memory: bool = True) -> Start:
    """`rdbot sim` on a free port and the data folder `data`, until /health answers (with `memory`,
    its RSS then and once its world steps); then stopped."""
    port, out = _free_port(), work / "sim.out"
    began = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "rdbot", "sim", "--port", str(port), "--data", str(data)],
                            stdout=out.open("w"), stderr=subprocess.STDOUT, env=_env(tree, cache))
    try:
        start = _time_start(proc, port, out, began)
        start.rss_mb["served"] = _memory(proc.pid)[0]
        if not memory:
            return start
        time.sleep(SIM_RUNNING_S)  # the world built and stepping (after the first start's warm-up)
        start.rss_mb[f"{SIM_RUNNING_S:.0f} s later"] = _memory(proc.pid)[0]
        return start
    finally:
        _stop(proc)


def _worker(brain_out: Path) -> int:
    pids = re.findall(r"brain ready \(pid (\d+)\)", brain_out.read_text())
    if not pids:
        raise RuntimeError(f"no worker announced itself:\n{brain_out.read_text()[-2000:]}")
    return int(pids[0])


def start_brain(tree: Path, cache: Path, work: Path, data: Path, token: str, *, memory: bool) -> Start:
    """`rdbot brain` on a null modem until /health answers; with `memory`, then the base, idle and driving."""
    from rdbot.run.nullmodem import NullModem

    port, out = _free_port(), work / "brain.out"
    env = _env(tree, cache)
    with NullModem() as cable:
        a, b = cable.paths
        began = time.monotonic()
        brain = subprocess.Popen([sys.executable, "-m", "rdbot", "brain", "--serial", a, "--port", str(port),
                                  "--data", str(data), "--virtual-base"],
                                 stdout=out.open("w"), stderr=subprocess.STDOUT, env=env)
        procs = [brain]
        try:
            start = _time_start(brain, port, out, began)
            if memory:
                _drive(start, tree, env, port, b, token, work, out, procs)
            return start
        finally:
            _stop(*reversed(procs))


def _drive(start: Start, tree: Path, env: dict[str, str], port: int, serial: str, token: str, work: Path,
           brain_out: Path, procs: list[subprocess.Popen]) -> None:
    """Start the base, read the worker's RSS idle, order a delivery, read it again while it drives."""
    url = f"http://127.0.0.1:{port}"
    time.sleep(0.5)  # the worker prints its line just after it serves
    pid = _worker(brain_out)
    start.rss_mb["served"] = _memory(pid)[0]
    base = [sys.executable, "-m", "rdbot", "base", "--serial", serial, "--brain-url", url,
            "--camera-token", token]
    log = (work / "base.out").open("w")
    procs.append(subprocess.Popen(base, stdout=log, stderr=subprocess.STDOUT, env=env))
    time.sleep(5.0)
    start.rss_mb["idle"] = _memory(pid)[0]
    staff = api_call(url, "POST", "/auth?role=staff", form=STAFF, timeout=CALL_S)[1]["token"]
    order = {"room": "F-032", "id": "bench-1"}
    status, answer = api_call(url, "POST", "/orders", staff, body=order, timeout=CALL_S)
    assert status < 300 and answer["ok"], (status, answer)
    time.sleep(8.0)
    state = api_call(url, "GET", "/status", staff, timeout=CALL_S)[1]["state"]
    start.rss_mb["driving"], start.rss_mb["peak"] = _memory(pid)
    start.rss_mb[f"state {state}"] = 0.0


_FILL = """
import sys, tempfile
from pathlib import Path
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.sites import demo_site
site = demo_site()
with tempfile.TemporaryDirectory() as folder:
    options = SimOptions(seed=0, people=2, orders=(sorted(site.rooms)[0],))
    sim = Simulation(site, Path(folder) / "fill.sqlite", options)
    sim.run_for(60.0)
"""


def _fill_cache(tree: Path, cache: Path) -> None:
    """Compile every kernel a served robot calls into `cache`, with `tree`'s own code (any revision):
    a short lock-step delivery, so that "warm" means every kernel cached, for both trees alike."""
    subprocess.run([sys.executable, "-c", _FILL], check=True, env=_env(tree, cache),
                   stdout=subprocess.DEVNULL)


def compile_python(tree: Path, commands: list[str]) -> None:
    """Unmeasured runs of `tree`'s code, so that the measured starts find its .pyc files: the cache
    filling (which imports the simulator), then one start of each command on that warm cache."""
    with tempfile.TemporaryDirectory(prefix="rdbot-startup-pyc-") as tmp:
        cache, data = Path(tmp) / "numba", Path(tmp) / "data"
        cache.mkdir()
        _fill_cache(tree, cache)
        for what in commands:
            if what == "sim":
                start_sim(tree, cache, Path(tmp), data, memory=False)
            else:
                start_brain(tree, cache, Path(tmp), data, "", memory=False)


def measure(tree: Path, what: str, *, memory: bool) -> tuple[Start, Start]:
    """A first start of `what` ("sim" or "brain") from `tree` (an empty numba cache, a new data folder),
    then a second one (the cache and the folder the first one left): cold and warm."""
    with tempfile.TemporaryDirectory(prefix="rdbot-startup-") as tmp:
        cache, data = Path(tmp) / "numba", Path(tmp) / "data"
        cache.mkdir()
        token = ""
        if what == "brain":  # the base's camera token, drawn as docs/running.md says, before the first start
            users = [sys.executable, "-m", "rdbot", "users", "--data", str(data), "camera-token"]
            token = subprocess.run(users, capture_output=True, text=True, check=True,
                                   env=_env(tree, Path(tmp) / "unused")).stdout.split()[-1]
        runs = []
        for index in range(2):
            if index == 1:
                _fill_cache(tree, cache)
            work = Path(tmp) / f"run{index}"
            work.mkdir()
            runs.append(start_sim(tree, cache, work, data) if what == "sim"
                        else start_brain(tree, cache, work, data, token, memory=memory and index == 1))
        return runs[0], runs[1]


def _row(name: str, starts: list[Start]) -> str:
    served = [s.served_s for s in starts]
    early = [s.served_s - s.url_s for s in starts if s.url_s is not None]
    printed = f"URL printed {statistics.median(early):+5.2f} s before serving" if early else "no URL printed"
    runs = ", ".join(f"{x:.2f}" for x in served)
    cpu = statistics.median(s.cpu_s for s in starts)
    return f"  {name:<28} {statistics.median(served):6.2f} s  (runs {runs}), CPU {cpu:5.2f} s; {printed}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="cold+warm pairs each (default 3)")
    parser.add_argument("--baseline", type=Path, default=None, metavar="TREE",
                        help="also measure this source tree (a checkout of the old commit) in the same run")
    parser.add_argument("--only", choices=("sim", "brain"), default=None, help="measure one command")
    parser.add_argument("--keep-pyc", action=argparse.BooleanOptionalAction, default=True,
                        help="keep each tree's .pyc files between starts, as an install does (default)")
    args = parser.parse_args()
    trees = {"this tree": HERE} | ({"baseline": args.baseline.resolve()} if args.baseline else {})
    commands = [args.only] if args.only else ["sim", "brain"]
    with tempfile.TemporaryDirectory(prefix="rdbot-startup-pycache-") as pycache:
        if args.keep_pyc:
            for index, tree in enumerate(trees.values()):
                _PYCACHE[tree] = Path(pycache) / str(index)
                compile_python(tree, commands)
        _report(args, trees, commands)


def _report(args: argparse.Namespace, trees: dict[str, Path], commands: list[str]) -> None:
    """Measure each tree's commands `args.runs` times, interleaved, and print the figures."""
    results: dict[tuple[str, str, str], list[Start]] = {}
    for index in range(args.runs):
        for what in commands:
            for name, tree in trees.items():
                cold, warm = measure(tree, what, memory=what == "brain" and index == 0)
                results.setdefault((name, what, "cold"), []).append(cold)
                results.setdefault((name, what, "warm"), []).append(warm)
                print(f"run {index + 1}: {name} {what}: cold {cold.served_s:.2f} s, "
                      f"warm {warm.served_s:.2f} s", file=sys.stderr, flush=True)
    load = os.getloadavg()[0]
    pyc = "kept" if args.keep_pyc else "as the environment has them"
    print(f"start to a served /health (wall seconds, median of {args.runs}; load average {load:.1f};"
          f" .pyc files {pyc})")
    for (name, what, temp), starts in results.items():
        print(_row(f"{name}: rdbot {what} {temp}", starts))
    for what in commands:
        for name in trees:
            cold = statistics.median(s.served_s for s in results[(name, what, "cold")])
            warm = statistics.median(s.served_s for s in results[(name, what, "warm")])
            print(f"  {name}: rdbot {what} cold / warm = {cold / warm:.2f}")
        if args.baseline:
            for unit in ("served_s", "cpu_s"):
                ours = statistics.median(getattr(s, unit) for s in results[("this tree", what, "warm")])
                theirs = statistics.median(getattr(s, unit) for s in results[("baseline", what, "warm")])
                print(f"  rdbot {what} warm ({'wall' if unit == 'served_s' else 'CPU'}): "
                      f"baseline / this tree = {theirs / ours:.2f}x")
    print("resident memory (MB)")
    for (name, what, temp), starts in results.items():
        for start in starts:
            if start.rss_mb:
                shown = ", ".join(f"{k} {v:.0f}" if v else k for k, v in start.rss_mb.items())
                print(f"  {name}: rdbot {what} ({temp}): {shown}")
                break


if __name__ == "__main__":
    main()
