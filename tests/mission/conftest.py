"""Fixtures for the mission tests; the helpers live in mission_support.py (a unique module name)."""

from __future__ import annotations

import pytest
from mission_support import Robot


@pytest.fixture
def robot() -> Robot:
    return Robot()
