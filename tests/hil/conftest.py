"""The simavr harness and its test sketch, built once per session with Debian's AVR toolchain."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from hilboard import Board

from rdbot.base.simavr import SIM_DIR, harness_binary

SKETCH = SIM_DIR / "test" / "boardtest"


def _need(tool: str) -> None:
    if shutil.which(tool) is None:
        pytest.skip(f"{tool} is not installed (apt-get install gcc-avr avr-libc arduino-core-avr arduino-mk "
                    "simavr libsimavr-dev libelf-dev)")


@pytest.fixture(scope="session")
def rdsim() -> Path:
    """The harness binary, built from firmware/sim."""
    _need("gcc")
    if not Path("/usr/include/simavr/sim_avr.h").exists():
        pytest.skip("libsimavr-dev is not installed")
    return harness_binary()


@pytest.fixture(scope="session")
def boardtest_elf(rdsim: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """firmware/sim/test/boardtest built for the Uno (arduino-mk) in a temporary folder."""
    _need("avr-gcc")
    out = tmp_path_factory.mktemp("boardtest")
    done = subprocess.run(["make", "-s", "-C", str(SKETCH), f"OBJDIR={out}"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return out / "boardtest_.elf"


@pytest.fixture
def board(boardtest_elf: Path) -> Iterator[Board]:
    b = Board(boardtest_elf)
    yield b
    b.close()
