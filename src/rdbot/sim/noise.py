"""Seeded noise for the simulator: independent streams per source, drawn in blocks so one draw is cheap."""

from __future__ import annotations

import numpy as np

_BLOCK = 1024


class NoiseStream:
    """Standard-normal and uniform [0, 1) draws from one seeded generator, buffered in blocks.

    The sequence depends only on the generator's seed, so a run is reproducible; each simulated
    noise source owns its own stream, so adding a source never shifts another's draws. Compiled
    code takes its draws in place: `reserve(count)` hands over the buffer and where they start.
    """

    __slots__ = ("_rng", "_normals", "_n", "_uniforms", "_u")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._normals = np.zeros(0)
        self._n = 0
        self._uniforms = np.zeros(0)
        self._u = 0

    def normal(self) -> float:
        """One standard-normal draw."""
        if self._n == len(self._normals):
            self._normals = self._rng.standard_normal(_BLOCK)
            self._n = 0
        self._n += 1
        return float(self._normals[self._n - 1])

    def reserve(self, count: int) -> tuple[np.ndarray, int]:
        """The next `count` standard-normal draws as (buffer, start): buffer[start:start + count]."""
        if self._n + count > len(self._normals):  # the rest of this block, then a fresh one: the same draws
            self._normals = np.concatenate((self._normals[self._n :], self._rng.standard_normal(_BLOCK)))
            self._n = 0
        start = self._n
        self._n += count
        return self._normals, start

    def uniform(self) -> float:
        """One uniform draw in [0, 1)."""
        if self._u == len(self._uniforms):
            self._uniforms = self._rng.random(_BLOCK)
            self._u = 0
        self._u += 1
        return float(self._uniforms[self._u - 1])

    def reserve_uniforms(self, count: int) -> tuple[np.ndarray, int]:
        """The next `count` uniform draws as (buffer, start): buffer[start:start + count]."""
        if self._u + count > len(self._uniforms):
            self._uniforms = np.concatenate((self._uniforms[self._u :], self._rng.random(_BLOCK)))
            self._u = 0
        start = self._u
        self._u += count
        return self._uniforms, start


def streams(seed: int, names: tuple[str, ...]) -> dict[str, NoiseStream]:
    """One independent stream per name, all derived from `seed`."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(seed).spawn(len(names))
    return {name: NoiseStream(np.random.default_rng(c)) for name, c in zip(names, children, strict=True)}
