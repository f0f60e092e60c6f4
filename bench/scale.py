"""The scale table of bench/scenario.py: how the full stack's cost grows with people, floor and deliveries.

Each row is one lock-step run of the full stack (world + base + link + brain + store, one core,
process_time) to the end of its deliveries, from the standard scenario (floor-f, six people,
F-032, F-024, F-041, the seed given) changing one thing: the people in the corridors (0, 6, 25,
100), the floor (floor-f x 4: `rdbot.sites.tiling`'s 2 x 2 wings of floor-f, 4 times its area
with the same rooms and markers per m², the same three rooms to deliver to, in the kitchen's
wing; with six people, then 24: the same people per m²), or the deliveries (1, 3, 6). Columns:
simulated seconds per CPU second (rtf), CPU ms per simulated second, and that cost against the
standard row's. Targets (issue 17): 100 people >= 1x 2179e89's six-people figure (run
`--baseline 2179e89` for it); floor-f x 4 within 1.5x floor-f's cost per simulated second.
"""

from __future__ import annotations

import time
from pathlib import Path

from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import Site, demo_site, load_site
from rdbot.sites.loader import SHIPPED
from rdbot.sites.tiling import tile_site

STANDARD = ("F-032", "F-024", "F-041")
SIX_DELIVERIES = (*STANDARD, "F-030", "F-028", "F-033")


def _run(site: Site, folder: Path, options: SimOptions) -> tuple[dict, float]:
    sim = scenario.simulation(site, folder, options)
    began = time.process_time()
    result = scenario.run(sim)
    cpu = time.process_time() - began
    sim.close()
    return result, cpu


def table(seed: int, folder: Path) -> list[str]:
    """The scale table's lines (see the module)."""
    floor_f = demo_site()
    big = load_site(tile_site(SHIPPED / "floor-f", folder / "floor-f-x4", 2, 2))
    rows = [("people", f"{n} people", floor_f, n, STANDARD) for n in (0, 6, 25, 100)]
    rows += [("floor", "floor-f x 4, 6 people", big, 6, STANDARD),
             ("floor", "floor-f x 4, 24 people (same per m2)", big, 24, STANDARD)]
    rows += [("deliveries", f"{len(orders)} deliveries", floor_f, 6, orders)
             for orders in (STANDARD[:1], SIX_DELIVERIES)]
    lines = [f"(d) scale: the full stack, seed {seed}; one thing changed from the standard run (floor-f, "
             "6 people, 3 deliveries)",
             f"    {'against':<11} {'run':<38} {'sim s':>7} {'rtf':>7} {'CPU ms/sim s':>13} {'vs std':>7}"
             f"  {'delivered, failed, collisions'}"]
    done = []
    for n, (against, label, site, people, orders) in enumerate(rows):
        result, cpu = _run(site, folder / f"scale-{n}", SimOptions(seed=seed, people=people, orders=orders))
        done.append((against, label, result, cpu, 1000 * cpu / float(result["sim_s"])))
    standard = next(cost for against, label, _, _, cost in done if label == "6 people")
    for against, label, result, cpu, cost in done:
        sim_s = float(result["sim_s"])
        outcome = f"{result['delivered']}, {result['failed']}, {result['collisions']}"
        lines.append(f"    {against:<11} {label:<38} {sim_s:7.0f} {sim_s / cpu:6.0f}x {cost:13.2f} "
                     f"{cost / standard:6.2f}x  {outcome}")
    lines.append("    targets: 100 people >= 1x 2179e89's 6-people rtf (--baseline 2179e89); floor-f x 4 "
                 "<= 1.5x floor-f's CPU ms per sim s")
    return lines
