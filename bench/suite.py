"""Suite benchmark: `rdbot scenario suite --jobs 2` against `--jobs 1`, throughput in simulated seconds
per wall second.

Run: `python bench/suite.py [--suite standard] [--jobs 1,2]`.

Each job count runs the whole suite once (every run in its own worker process, as the CLI does),
alternating; the merged results must agree (`comparable`), and the figures are the suite's
simulated seconds per wall second and per CPU second of its runs. Wall clock is what `--jobs`
buys, so the machine's load (other processes) matters: the one-minute load average is printed
before and after each, and the ratio of two counts is only meaningful measured in one sitting.
On a loaded machine (other processes on the cores) wall clock cannot show what the schedule
does, so `schedule` also replays it from the first count's CPU seconds per run: the time N idle
workers would take (each taking the next run as it finishes one) with the runs started in the
suite's order and longest first (`rdbot.record.schedule`), against the runs' CPU seconds / N.
"""

from __future__ import annotations

import argparse
import json
import os

from rdbot.record.schedule import longest_first
from rdbot.record.suite import comparable, load_suite, run_suite


def makespan(cpu_s: list[float], order: list[int], workers: int) -> float:
    """How long `workers` idle workers take over runs of `cpu_s` seconds started in `order`."""
    free = [0.0] * workers
    for i in order:
        free[free.index(min(free))] += cpu_s[i]
    return max(free)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="standard")
    parser.add_argument("--jobs", default="1,2", help="job counts to compare, in order (default 1,2)")
    args = parser.parse_args()
    suite = load_suite(args.suite)
    figures: dict[str, object] = {"suite": suite.name, "runs": len(suite.runs), "cpus": os.cpu_count()}
    first, cpu_s = None, []
    for jobs in (int(j) for j in args.jobs.split(",")):
        load_before = os.getloadavg()[0]
        merged = run_suite(suite, jobs=jobs)
        first = first or comparable(merged)
        cpu_s = cpu_s or [run["cpu_s"] for run in merged["runs"]]
        figures[f"jobs_{jobs}"] = {
            "sim_s": merged["sim_s"], "wall_s": merged["wall_s"],
            "sim_s_per_wall_s": merged["sim_s_per_wall_s"],
            "sim_s_per_cpu_s": round(merged["sim_s"] / merged["cpu_s"], 1), "failed": merged["failed"],
            "load_1min_before_after": [round(load_before, 1), round(os.getloadavg()[0], 1)],
            "same_result_as_the_first": comparable(merged) == first,
        }
    counts = [k for k in figures if k.startswith("jobs_")]
    if len(counts) >= 2:
        a, b = figures[counts[0]], figures[counts[-1]]
        figures["throughput_ratio"] = round(b["sim_s_per_wall_s"] / a["sim_s_per_wall_s"], 2)  # type: ignore[index]
    suite_order, longest = list(range(len(cpu_s))), longest_first(suite.runs)
    figures["schedule"] = {
        "cpu_s_per_run": cpu_s, "longest_first": [suite.runs[i].name for i in longest],
        **{f"jobs_{n}": {"suite_order_s": round(makespan(cpu_s, suite_order, n), 2),
                         "longest_first_s": round(makespan(cpu_s, longest, n), 2),
                         "ideal_s": round(sum(cpu_s) / n, 2)}
           for n in sorted({int(j) for j in args.jobs.split(",")})},
    }
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
