"""A brain killed while the base still carries out its last command resumes where the robot truly is.

Lock-step runs through the real wire: the brain is replaced (at once, or after hanging a moment)
while the base is mid-pivot or mid-drive. The saved pose foresees the base finishing the pivot,
or driving on to its watchdog; the new brain comes sooner, so the robot is short of that. From
the base's counters (IMU yaw, odometer) saved with the pose and read again in its first packet,
the new brain knows how far short: its estimate stays within a few degrees and centimetres of the
truth, where the foreseen pose alone was off by up to 55 degrees or 0.7 m.
"""

from __future__ import annotations

import math
import statistics

import pytest

from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.sites import demo_site

SITE = demo_site()


def _errors(sim: Simulation) -> tuple[float, float]:
    """The brain's position error (m) and heading error (degrees) against the world's true pose."""
    snap = sim.service.core.snapshot()
    truth = sim.world.truth
    heading = math.remainder(math.radians(snap["angle"]) - truth.theta, math.tau)
    return math.hypot(snap["x"] - truth.x, snap["y"] - truth.y), abs(math.degrees(heading))


def _on_the_way(tmp_path, seed: int, room: str, after_s: float) -> Simulation:
    """A run to `room`, `after_s` seconds after the robot left the kitchen."""
    sim = scenario.simulation(SITE, tmp_path, SimOptions(seed=seed, orders=(room,)))
    assert sim.run_for(300.0, until=lambda: sim.state == "GOING_TO_ROOM")
    sim.run_for(after_s)
    return sim


def _replace_brain(sim: Simulation, hang_s: float) -> None:
    if hang_s:
        sim.hang_brain(hang_s)
    else:
        sim.restart_brain()


@pytest.mark.parametrize("hang_s", [0.0, 0.3])
def test_a_brain_replaced_mid_pivot_resumes_facing_the_way_the_robot_faces(tmp_path, hang_s):
    # The about-turn at the kitchen (seed 0, to F-030): half a second in, the base is a third of
    # the way round. Resumed facing the pivot's end, the brain was 15-55 degrees off for seconds.
    sim = _on_the_way(tmp_path, 0, "F-030", 0.5)
    _replace_brain(sim, hang_s)
    assert sim.brain_restarts == 1
    sim.run_for(1.0)
    samples = []
    for _ in range(10):  # a second of the new brain's own turning, during which any estimate lags
        sim.run_for(0.1)  # the truth by up to a packet's turn (6 degrees): the median, not the worst
        samples.append(_errors(sim))
    assert max(position_m for position_m, _ in samples) < 0.1, samples
    assert statistics.median(heading_deg for _, heading_deg in samples) < 3.0, samples


@pytest.mark.parametrize("hang_s", [0.0, 1.0])
def test_a_brain_replaced_mid_drive_resumes_where_the_drive_went(tmp_path, hang_s):
    # Mid-corridor to F-041 (seed 4): resumed at the watchdog's reach (3 s of driving on), the
    # brain was 0.4-0.7 m ahead of the robot.
    sim = _on_the_way(tmp_path, 4, "F-041", 60.0)
    _replace_brain(sim, hang_s)
    sim.run_for(0.2)
    position_m, heading_deg = _errors(sim)
    assert position_m < 0.1 and heading_deg < 3.0, (position_m, heading_deg)
