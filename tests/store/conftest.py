"""Fixtures for the store tests; the helpers live in store_support.py (a unique module name)."""

from __future__ import annotations

import pytest
from store_support import Shell

from rdbot.store import Store


@pytest.fixture
def store(tmp_path):
    with Store(tmp_path / "rdbot.db") as opened:
        yield opened


@pytest.fixture
def shell(store):
    return Shell(store)
