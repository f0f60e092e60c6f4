"""A noisy line loses nothing (issue 12, finding 10): the shipped scenarios under line faults.

Each scenario runs once clean and once under each mix of faults (the line drops bytes, flips
bits, is cut for 5 s): every order is delivered, nothing is hit, and the localisation error stays
within 1.5x of the clean run's. What makes it hold: checked commands (a damaged one is dropped,
not obeyed), the odometer telemetry (a lost packet loses no distance), the estimate driving on
with the base while the line is cut (the brain's guess, taken back by the next packet), the odometry
scale weighed over several drives (one far, noisy sighting once taught it 1.3 % wrong), side walls
matched only when they face the ranger squarely (a person beside the robot was taken for one), the
pilot sending again a pivot the base never began, and the base's own rangers.
"""

from __future__ import annotations

import pytest

from rdbot.protocol import parse_faults
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import demo_site

SITE = demo_site()
# The run of the finding, and the standard scenario of bench/scenario.py and docs/running.md.
SCENARIOS = {
    "finding": {"seed": 5150, "people": 4, "orders": ("F-030", "F-041", "F-024")},
    "standard": {"seed": 1, "people": 6, "orders": ("F-032", "F-024", "F-041")},
}
MIXES = {
    "finding": ("flip=0.002", "drop=0.02", "drop=0.02,flip=0.002,cut=60+5"),
    "standard": ("drop=0.02,flip=0.002,cut=60+5",),
}
CASES = [
    pytest.param(name, mix, id=f"{name}-{mix}")
    for name, mixes in MIXES.items() for mix in mixes
]


def _run(tmp_path, name: str, faults: str) -> dict:
    options = SimOptions(**SCENARIOS[name], faults=parse_faults(faults))
    sim = scenario.simulation(SITE, tmp_path, options)
    try:
        return scenario.run(sim)
    finally:
        sim.close()


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> dict[str, dict]:
    """Each scenario without faults, run once for the module."""
    return {name: _run(tmp_path_factory.mktemp(name), name, "none") for name in SCENARIOS}


@pytest.mark.parametrize(("name", "faults"), CASES)
def test_a_noisy_line_delivers_everything_hits_nothing_and_stays_placed(tmp_path, clean, name, faults):
    result = _run(tmp_path, name, faults)
    errors = result["protocol_errors"]
    assert errors["telemetry_crc_failures"] + errors["telemetry_dropped_bytes"] > 1000, "faults happened"
    assert result["delivered"] == len(SCENARIOS[name]["orders"]), result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    assert result["final_state"] == "MISSION_IDLE"
    base = clean[name]
    assert result["loc_error_mean_m"] <= 1.5 * base["loc_error_mean_m"], (result, base)
    assert result["loc_error_max_m"] <= 1.5 * base["loc_error_max_m"], (result, base)
