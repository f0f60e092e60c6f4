"""Builds the Uno image once a session, for the build tests (tests/conftest.py builds the host library)."""

from __future__ import annotations

import subprocess

import pytest

from rdbot.base.firmware import FIRMWARE_DIR


@pytest.fixture(scope="session")
def avr_build() -> str:
    """`make -C firmware/base` (the Uno image and its budget check); its output."""
    result = subprocess.run(["make", "-C", str(FIRMWARE_DIR)], capture_output=True, text=True)
    assert result.returncode == 0, f"make -C firmware/base failed:\n{result.stdout}\n{result.stderr}"
    return result.stdout
