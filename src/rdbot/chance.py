"""Chance, injected like time: cores draw delivery codes and run ids from a `Chance` they are given.

`OS_CHANCE` is the operating system's cryptographic generator (the `secrets` module, which has both
methods): the source every shell uses unless it means to replay a run. `Seeded` draws the same
values for the same seed, for tests and replays; never for a deployed robot.
"""

from __future__ import annotations

import random
import secrets
from typing import Protocol


class Chance(Protocol):
    """Where a core's random draws come from."""

    def randbelow(self, exclusive_upper_bound: int) -> int:
        """A uniform integer in [0, exclusive_upper_bound)."""
        ...

    def token_hex(self, nbytes: int) -> str:
        """`nbytes` random bytes as hexadecimal text."""
        ...


OS_CHANCE: Chance = secrets


class Seeded:
    """A reproducible `Chance` (random.Random): the same seed draws the same values."""

    def __init__(self, seed: int) -> None:
        self._rng = random.Random(seed)

    def randbelow(self, exclusive_upper_bound: int) -> int:
        """A uniform integer in [0, exclusive_upper_bound)."""
        return self._rng.randrange(exclusive_upper_bound)

    def token_hex(self, nbytes: int) -> str:
        """`nbytes` random bytes as hexadecimal text."""
        return self._rng.randbytes(nbytes).hex()
