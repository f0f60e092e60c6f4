"""Event stepping against the fixed step, its reference: the same scenarios, the same outcomes (issue 17).

Both modes integrate the body's motion exactly (`kernels.glide`: a fixed step is a 5 ms span), draw
the same noise on the same 5 ms grid, meet every event at the fixed step's tick at or after it, and
give the base the same gyro samples (a span hands it one per 5 ms cell, `World.gyro_samples`, which
it integrates one by one as a base ticking every 5 ms does). So the two runs of a shipped scenario
are the same run. The issue's checks, on every run of the shipped `standard` suite: the same
deliveries in the same order, no collision in one that the other lacks, final poses within 2 cm,
the localisation error's mean and max within 10 %.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from rdbot.cli import main
from rdbot.record.suite import load_suite, sim_options
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import demo_site, resolve_site

SITE = demo_site()
STANDARD = {entry.name: entry for entry in load_suite("standard").runs}


def _run(folder: Path, stepping: str, name: str) -> tuple[dict, tuple[float, float]]:
    entry = STANDARD[name]
    site = resolve_site(entry.site)
    options = dataclasses.replace(sim_options(site, entry), stepping=stepping)
    sim = scenario.simulation(site, folder / stepping, options)
    assert sim.events == (stepping == "event")
    result = scenario.run(sim, max_sim_s=entry.max_sim_s)
    truth = sim.world.truth
    sim.close()
    return result, (truth.x, truth.y)


def _assert_within_10_percent(event: dict, fixed: dict, key: str) -> None:
    assert abs(event[key] - fixed[key]) <= 0.1 * fixed[key], (key, event[key], fixed[key])


@pytest.mark.parametrize("name", list(STANDARD))
def test_event_and_fixed_stepping_agree_on_every_shipped_scenario(tmp_path, name):
    (fixed, fixed_at), (event, event_at) = (_run(tmp_path, mode, name) for mode in ("fixed", "event"))
    outcome = [(d["room"], d["status"]) for d in fixed["deliveries"]]
    assert outcome == [(d["room"], d["status"]) for d in event["deliveries"]], "the same deliveries, in order"
    assert outcome and all(status == "delivered" for _, status in outcome)
    assert event["collision_log"] == fixed["collision_log"] == [], "no collision in either"
    assert math.dist(fixed_at, event_at) < 0.02, (fixed_at, event_at)
    _assert_within_10_percent(event, fixed, "loc_error_mean_m")
    _assert_within_10_percent(event, fixed, "loc_error_max_m")


def test_the_two_runs_drive_the_same_to_rounding(tmp_path):
    """Both integrate the same motion with the same noise at the same ticks, so the first metre of a
    delivery is the same: the same commands at the same times, the same wheels and ranges, the
    true pose to rounding."""
    sims = [scenario.simulation(SITE, tmp_path / mode, SimOptions(stepping=mode, seed=3, orders=("F-030",)))
            for mode in ("fixed", "event")]
    seen: list[list[tuple]] = [[], []]
    for sim, log in zip(sims, seen, strict=True):
        write = sim.brain_link.write

        def tapped(data, sim=sim, log=log, write=write) -> None:
            log.append((sim.now, bytes(data)))
            write(data)

        sim.brain_link.write = tapped
    fixed, event = sims
    assert event.run_for(120.0, until=lambda: event.world.distance_m > 1.0)
    assert fixed.run_for(120.0, until=lambda: fixed.now >= event.now)
    assert fixed.now == event.now, "the same tick"
    assert seen[0] == seen[1] and len(seen[0]) > 10, "the brain sent the same commands at the same times"
    assert fixed.base.wheels_pwm == event.base.wheels_pwm != (0, 0)
    assert fixed.world.ranges_cm == event.world.ranges_cm
    one, other = fixed.world.truth, event.world.truth
    assert math.hypot(one.x - other.x, one.y - other.y) < 1e-9 and abs(one.theta - other.theta) < 1e-9
    for sim in sims:
        sim.close()


def test_a_stepping_that_does_not_exist_is_refused_by_name():
    with pytest.raises(ValueError, match="SimOptions.stepping must be one of event, fixed, got 'sideways'"):
        SimOptions(stepping="sideways")


def test_the_command_line_runs_a_scenario_in_fixed_steps(capsys, tmp_path: Path):
    out = tmp_path / "summary.json"
    argv = ["scenario", "run", "--orders", "F-030", "--seed", "3", "--step", "fixed", "--json", str(out)]
    status = main(argv)
    assert status == 0, capsys.readouterr().out
    assert json.loads(out.read_text())["delivered"] == 1
