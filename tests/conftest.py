"""Fixtures shared across areas: the base firmware's host build."""

from __future__ import annotations

import pytest

from rdbot.base.firmware import build_host_library, load_library


@pytest.fixture(scope="session")
def library():
    """The base firmware's core built for this machine (make -C firmware/base host), loaded."""
    return load_library(build_host_library())
