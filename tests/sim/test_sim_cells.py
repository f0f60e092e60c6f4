"""The people's cell list finds exactly who is within reach, however they walked since it was built."""

from __future__ import annotations

import numpy as np
import pytest

from rdbot.sim.scenery.cells import CellList


def _brute(xy: np.ndarray, x: float, y: float, reach: float) -> list[int]:
    return [k for k in range(len(xy)) if np.hypot(xy[k, 0] - x, xy[k, 1] - y) <= reach]


def test_near_finds_exactly_the_rows_within_reach_after_people_walked_on():
    rng = np.random.default_rng(7)
    xy = np.column_stack([rng.uniform(0, 41, 300), rng.uniform(0, 113, 300)])
    cells = CellList(41.0, 2.0)
    cells.rebuild(xy, 10.0, fastest_mps=1.4)
    for later in (10.0, 10.05, 10.1):
        step = rng.uniform(-1, 1, xy.shape)
        step *= (1.4 * (later - 10.0)) / np.maximum(np.hypot(step[:, 0], step[:, 1]), 1e-9)[:, None]
        moved = xy + step  # nobody farther than 1.4 m/s allows
        for x, y, reach in [(0.0, 0.0, 3.0), (20.5, 56.5, 2.5), (40.9, 112.9, 4.0), (10.0, 30.0, 0.5)]:
            assert cells.near(moved, x, y, reach, later).tolist() == _brute(moved, x, y, reach)


def test_an_empty_crowd_has_nobody_near_and_bad_sizes_are_refused():
    cells = CellList(10.0, 2.0)
    cells.rebuild(np.zeros((0, 2)), 0.0, 1.0)
    assert cells.near(np.zeros((0, 2)), 1.0, 1.0, 5.0, 0.0).tolist() == []
    with pytest.raises(ValueError, match="cell_m"):
        CellList(10.0, 0.0)
