"""Recording benchmark: what `--record` costs a lock-step run, its size, and how fast a replay goes.

Run: `python bench/record.py [--seed 1] [--repeat 2]`.

The standard scenario (floor-f, one robot, six pedestrians, three deliveries F-032, F-024,
F-041, seed fixed), run in this process `--repeat` times each way, alternating:
- real-time factor = simulated seconds per CPU second of this process (process_time: every
  thread, the SDK's compression threads included; other load on the machine does not count),
  without a recorder and with one writing an MCAP file (target: at most 10 % slower); the best
  run of each kind is kept, both figures printed; the scenario's own wall-clock factor too;
- the recording's size: bytes per simulated minute;
- replay speed: `rdbot replay`'s work (reading the file, then a fresh brain fed every tick)
  in brain seconds per CPU second, next to the lock-step run's real-time factor (target: at
  least as fast), and whether it was identical.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import baseline
from rdbot.record.reader import read
from rdbot.record.recorder import Recorder
from rdbot.record.replay import replay
from rdbot.record.sinks import FileSink
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import demo_site

ORDERS = ("F-032", "F-024", "F-041")
PEOPLE = 6


def run(seed: int, folder: Path, record: Path | None) -> tuple[dict[str, Any], float]:
    """The standard scenario, recorded to `record` if given; its summary and CPU seconds."""
    sim = scenario.simulation(demo_site(), folder, SimOptions(seed=seed, people=PEOPLE, orders=ORDERS))
    recorder = None
    if record is not None:
        recorder = Recorder.for_simulation(sim)
        recorder.record_to(FileSink(record))
    began = time.process_time()
    result = scenario.run(sim)
    if recorder is not None:
        recorder.close()  # the file's last chunk and summary are part of the cost
    cpu = time.process_time() - began
    sim.close()
    return result, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="rdbot-bench-record-") as tmp:
        folder = Path(tmp)
        plain: list[float] = []
        recorded: list[float] = []
        wall: dict[str, list[float]] = {"without": [], "with": []}  # the scenario's own wall-clock RTF
        sim_s = 0.0
        path = folder / "run.mcap"
        run(args.seed, folder / "warm-up", None)  # numba's compilation and the caches, once
        for i in range(args.repeat):
            result, cpu = run(args.seed, folder / f"plain-{i}", None)
            plain.append(result["sim_s"] / cpu)
            wall["without"].append(result["rtf"])
            path.unlink(missing_ok=True)
            result, cpu = run(args.seed, folder / f"recorded-{i}", path)
            recorded.append(result["sim_s"] / cpu)
            wall["with"].append(result["rtf"])
            sim_s = result["sim_s"]
        size = path.stat().st_size
        began = time.process_time()
        recording = read(path)
        read_cpu = time.process_time() - began
        outcome = replay(recording, demo_site())
        replay_cpu = read_cpu + outcome.cpu_s
    best_plain, best_recorded = max(plain), max(recorded)
    figures = {
        "scenario": f"floor-f, {PEOPLE} people, {len(ORDERS)} deliveries, seed {args.seed}, "
                    f"{sim_s:.0f} s simulated",
        "rtf_without_record": round(best_plain, 1),
        "rtf_with_record": round(best_recorded, 1),
        "record_overhead_pct": round(100 * (best_plain / best_recorded - 1), 1),
        "all_runs_rtf": {"without": [round(r, 1) for r in plain], "with": [round(r, 1) for r in recorded]},
        "wall_clock_rtf": wall,
        "bytes": size,
        "bytes_per_sim_minute": round(size / (sim_s / 60)),
        "replay_identical": outcome.identical,
        "replay_read_cpu_s": round(read_cpu, 2),
        "replay_brain_cpu_s": round(outcome.cpu_s, 2),
        "replay_sim_s_per_cpu_s": round(outcome.brain_s / replay_cpu, 1),
        "lockstep_sim_s_per_cpu_s": round(best_plain, 1),
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    baseline.main_or_compare(main)
