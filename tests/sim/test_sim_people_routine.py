"""The crowd's compiled routine (kernels.minds) changes nothing: a run where the rules decide for everyone
at every think walks everyone the same way as one where the routine settles most of them, near the
robot too. Not always to the bit: the compiled hypot (the C library's) and CPython's math.hypot
differ in the last bit for about 1 in 200 inputs, so a position may differ by 1e-16 m."""

from __future__ import annotations

import numpy as np

from rdbot.base.hal import WheelDrive
from rdbot.geometry import Pose
from rdbot.sim.kernels import layout, minds
from rdbot.sim.world import World

STEP = 0.005


def _walk(hall, seconds: float) -> np.ndarray:
    world = World(hall, Pose(1.0, 1.1, 0.0), seed=5, people=20)
    slow = WheelDrive(120, True, False)
    world.drive(slow, slow)  # the robot drives among them: people near it go through the rules
    for _ in range(round(seconds / STEP)):
        world.step(STEP)
    return np.array([(p.x, p.y, p.vx, p.vy) for p in world.people])


def _everyone_to_the_rules(*args):
    flags = args[-1]
    flags[:] = True
    return len(flags)


def test_the_routine_gives_the_rules_own_answers(hall, monkeypatch):
    compiled, near_and_settled = minds.routine, []

    def counting(walkers, minds_array, routes, robot, now, waypoint_m, notice_m, *rest):
        flagged = compiled(walkers, minds_array, routes, robot, now, waypoint_m, notice_m, *rest)
        x, y = walkers[:, layout.DISC_X], walkers[:, layout.DISC_Y]
        near = np.hypot(x - robot[0], y - robot[1]) <= notice_m
        near_and_settled.append(int((near & ~rest[-1]).sum()))
        return flagged

    monkeypatch.setattr(minds, "routine", counting)
    settled = _walk(hall, 30.0)
    assert sum(near_and_settled) > 0  # the routine kept people clear of the robot, not only far from it
    monkeypatch.setattr(minds, "routine", _everyone_to_the_rules)
    ruled = _walk(hall, 30.0)
    assert np.abs(ruled - settled).max() < 1e-12
    assert (ruled == settled).all(axis=1).sum() >= len(settled) - 2  # nearly everyone to the bit
