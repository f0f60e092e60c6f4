"""Builds the firmware once a session (the host library for every test, the AVR image for the build tests)."""

from __future__ import annotations

import subprocess

import pytest

from rdbot.base.firmware import FIRMWARE_DIR, build_host_library, load_library


@pytest.fixture(scope="session")
def library():
    """The core's host build, freshly made from firmware/base/core."""
    return load_library(build_host_library())


@pytest.fixture(scope="session")
def avr_build() -> str:
    """`make -C firmware/base` (the Uno image and its budget check); its output."""
    result = subprocess.run(["make", "-C", str(FIRMWARE_DIR)], capture_output=True, text=True)
    assert result.returncode == 0, f"make -C firmware/base failed:\n{result.stdout}\n{result.stderr}"
    return result.stdout
