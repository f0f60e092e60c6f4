"""Fixtures of the simulator's tests: a 20 m corridor and a 6 m hall (see sim_floors.py)."""

from __future__ import annotations

import pytest
from sim_floors import MPP, corridor_walls

from rdbot.sim.floor import Floor


@pytest.fixture(scope="session")
def corridor() -> Floor:
    """20 m long, 1.8 m wide, closed at both ends (its inside spans x 0.2..20.2, y 0.2..2.0)."""
    return Floor(corridor_walls(1.8, 20.0), MPP)


@pytest.fixture(scope="session")
def hall() -> Floor:
    """A 6 m x 6 m empty room."""
    return Floor(corridor_walls(6.0, 6.0), MPP)
