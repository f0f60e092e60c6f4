"""Suite benchmark: `rdbot scenario suite --jobs 2` against `--jobs 1`, throughput in simulated seconds
per wall second.

Run: `python bench/suite.py [--suite standard] [--jobs 1,2]`.

Each job count runs the whole suite once (every run in its own worker process, as the CLI does),
alternating; the merged results must agree (`comparable`), and the figures are the suite's
simulated seconds per wall second and per CPU second of its runs. Wall clock is what `--jobs`
buys, so the machine's load (other processes) matters: the one-minute load average is printed
before and after each, and the ratio of two counts is only meaningful measured in one sitting.
"""

from __future__ import annotations

import argparse
import json
import os

from rdbot.record.suite import comparable, load_suite, run_suite


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="standard")
    parser.add_argument("--jobs", default="1,2", help="job counts to compare, in order (default 1,2)")
    args = parser.parse_args()
    suite = load_suite(args.suite)
    figures: dict[str, object] = {"suite": suite.name, "runs": len(suite.runs), "cpus": os.cpu_count()}
    first = None
    for jobs in (int(j) for j in args.jobs.split(",")):
        load_before = os.getloadavg()[0]
        merged = run_suite(suite, jobs=jobs)
        first = first or comparable(merged)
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
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
