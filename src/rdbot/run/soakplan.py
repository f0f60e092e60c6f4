"""The chaos soak's plan, without I/O: a seed, a length and a kill period in; timed faults and rooms out.

`plan(seed, minutes, kill_every_s)` draws every fault the soak injects (`Fault`), in time order,
from one seeded generator: the same arguments give the same faults at the same times. Each kind
recurs at intervals drawn uniformly between half and one and a half times its mean period
(`Rates`; the brain worker's kill-9 at `kill_every_s`), the first one period after the start.
Every fault is over before the end (a pulled line is plugged back in, dropped dashboards
reconnect), so the soak then only waits for the open orders to finish. `rooms` is the endless,
seeded choice of rooms a nurse orders to.
"""

from __future__ import annotations

import enum
import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass


class FaultKind(enum.StrEnum):
    """What the soak does to the running stack."""

    KILL = "kill"  # kill -9 the brain worker (its supervisor starts another)
    CUT = "cut"  # pull the serial line for `duration_s` (nothing passes either way)
    NOISE = "noise"  # a burst of `size` random bytes into one end's input (`end`: 0 the brain, 1 the base)
    CLIENTS = "clients"  # `size` dashboard sockets drop without a close frame, back after `duration_s`
    FLOOD = "flood"  # orders until the queue is full, then `size` of the queued ones cancelled


@dataclass(frozen=True, slots=True)
class Fault:
    """One fault, `at_s` seconds after the soak's start."""

    at_s: float
    kind: FaultKind
    duration_s: float = 0.0
    size: int = 0
    end: int = 0

    def describe(self) -> str:
        """One line for the log."""
        if self.kind is FaultKind.KILL:
            return "kill -9 the brain worker"
        if self.kind is FaultKind.CUT:
            return f"pull the serial line for {self.duration_s:.1f} s"
        if self.kind is FaultKind.NOISE:
            return f"{self.size} bytes of noise into the {('brain', 'base')[self.end]}'s input"
        if self.kind is FaultKind.CLIENTS:
            return f"drop {self.size} dashboard socket(s) for {self.duration_s:.1f} s"
        return f"fill the queue, then cancel {self.size} queued order(s)"


@dataclass(frozen=True, slots=True)
class Rates:
    """Mean seconds between two faults of each kind but kills, and the bounds of their sizes."""

    cut_every_s: float = 45.0
    cut_s: tuple[float, float] = (1.0, 10.0)
    noise_every_s: float = 25.0
    noise_bytes: tuple[int, int] = (16, 512)
    clients_every_s: float = 20.0
    clients_away_s: tuple[float, float] = (0.5, 8.0)
    flood_every_s: float = 80.0
    flood_cancels: tuple[int, int] = (1, 4)


DASHBOARDS = 4
"""Dashboard sockets the soak keeps open (a CLIENTS fault drops 1 to all of them)."""


def plan(seed: int, minutes: float, kill_every_s: float, rates: Rates = Rates()) -> list[Fault]:
    """Every fault of a soak of `minutes`, in time order; ValueError naming the argument if one is bad."""
    if seed < 0:
        raise ValueError(f"seed must be 0 or more, got {seed}")
    if not minutes > 0:
        raise ValueError(f"minutes must be positive, got {minutes}")
    if not kill_every_s > 0:
        raise ValueError(f"kill_every_s must be positive, got {kill_every_s}")
    rng = random.Random(seed)
    end_s = minutes * 60.0
    faults: list[Fault] = []
    for kind, every_s in ((FaultKind.KILL, kill_every_s), (FaultKind.CUT, rates.cut_every_s),
                          (FaultKind.NOISE, rates.noise_every_s), (FaultKind.CLIENTS, rates.clients_every_s),
                          (FaultKind.FLOOD, rates.flood_every_s)):
        at_s = every_s * rng.uniform(0.5, 1.5)
        while at_s < end_s:
            fault = _draw(rng, kind, at_s, rates)
            if at_s + fault.duration_s < end_s:
                faults.append(fault)
            at_s += every_s * rng.uniform(0.5, 1.5)
    return sorted(faults, key=lambda f: (f.at_s, f.kind))


def _draw(rng: random.Random, kind: FaultKind, at_s: float, rates: Rates) -> Fault:
    if kind is FaultKind.CUT:
        return Fault(at_s, kind, duration_s=rng.uniform(*rates.cut_s))
    if kind is FaultKind.NOISE:
        return Fault(at_s, kind, size=rng.randint(*rates.noise_bytes), end=rng.randint(0, 1))
    if kind is FaultKind.CLIENTS:
        away_s = rng.uniform(*rates.clients_away_s)
        return Fault(at_s, kind, duration_s=away_s, size=rng.randint(1, DASHBOARDS))
    if kind is FaultKind.FLOOD:
        return Fault(at_s, kind, size=rng.randint(*rates.flood_cancels))
    return Fault(at_s, kind)


def rooms(seed: int, names: Sequence[str], who: str = "nurse") -> Iterator[str]:
    """The rooms `who` orders to, one after another, drawn from `names` (seeded, endless)."""
    if not names:
        raise ValueError("names must hold at least one room")
    rng = random.Random(f"rooms-{who}-{seed}")
    while True:
        yield rng.choice(names)


def noise(seed: int, fault: Fault) -> bytes:
    """The bytes of a NOISE fault (seeded by the soak's seed and the fault's time)."""
    return random.Random(f"noise-{seed}-{fault.at_s!r}").randbytes(fault.size)
