"""The order a suite's runs start in: the longest first, so that `--jobs` workers finish together.

    order = longest_first(suite.runs)      # indexes into suite.runs, the dearest run first

A suite's runs differ in length (one delivery to a near room against three to the far end), and
each worker takes the next run as it finishes one. Started in the suite's order, a long run left
for last goes on alone while the other workers stand idle; started longest first (Graham's LPT
rule), the last to start are the shortest, and the workers finish about together.

A run's cost is estimated before it runs, from its options alone (nothing is run or planned):
each order is a round trip from the kitchen to its room, the Manhattan distance between the poses
the robot stands at, each way (floor-f's corridors run along the axes: within 10 % of the planned
path), at DRIVE_S_PER_M simulated seconds a metre (turns, slowing for people and doors), plus
STOP_S for the people at both ends (loading, typing the code, taking the tray); `max_sim_s` caps
it. A simulated second costs more CPU with people in the corridors (PERSON_COST a person) and
over a faulty line (FAULTS_COST: resends and resynchronising). The figures were fitted to the
standard suite on this project's machines; an estimate only orders the starts, so the results
and the merged report, which stays in the suite's order, do not depend on it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rdbot.record.suite import Entry
    from rdbot.sites import Site

DRIVE_S_PER_M = 4.2  # simulated seconds per metre of a round trip (standard suite: 4.17)
STOP_S = 37.0  # simulated seconds per order spent standing at the kitchen and the room
PERSON_COST = 1 / 200  # each person in the corridors adds this share to a simulated second's CPU
FAULTS_COST = 1.3  # a faulty line (drops, flips, cuts) multiplies a simulated second's CPU by this


def estimated_cost(entry: Entry, site: Site) -> float:
    """The run's cost, in simulated seconds weighted by their CPU (comparable between runs only)."""
    kitchen = site.place("kitchen").pose
    trip_m = 0.0
    for room in entry.orders:
        stop = site.place(room).pose  # where the robot stands to deliver
        trip_m += 2 * (abs(stop.x - kitchen.x) + abs(stop.y - kitchen.y))
    sim_s = DRIVE_S_PER_M * trip_m + STOP_S * len(entry.orders)
    if entry.max_sim_s is not None:
        sim_s = min(sim_s, entry.max_sim_s)
    return sim_s * (1 + PERSON_COST * entry.people) * (FAULTS_COST if entry.faults else 1.0)


def longest_first(entries: Sequence[Entry]) -> list[int]:
    """The indexes of `entries`, the dearest run first (equal estimates in the suite's order); a run
    whose site or rooms cannot be read counts as cheap (it will fail fast, with its own error)."""
    from rdbot.sites import SiteError, resolve_site

    sites: dict[str, Site | None] = {}
    costs = []
    for entry in entries:
        if entry.site not in sites:
            try:
                sites[entry.site] = resolve_site(entry.site)
            except (SiteError, OSError, ValueError):
                sites[entry.site] = None
        site = sites[entry.site]
        try:
            costs.append(estimated_cost(entry, site) if site is not None else 0.0)
        except KeyError:  # an unknown room: load_suite refuses it, but an Entry may be built by hand
            costs.append(0.0)
    return sorted(range(len(entries)), key=lambda i: -costs[i])
