"""What comes into the brain: telemetry bytes through the wire's edge, and whether the link to the base lives.

`Intake` turns each tick's bytes into `Sensed` packets (metres, radians, fractions: see
`rdbot.protocol.sensed`), keeps the last one and when it came, and watches the line: no valid
packet for `telemetry_loss_s` and the link counts as lost until the next one; a packet more than
`_OVERDUE_PERIODS` periods late is overdue (its distance is not in the estimate yet). Requests
are checked to be `Request` values here; what they ask is the mission's to judge.
"""

from __future__ import annotations

from collections.abc import Callable

from rdbot.brain.config import BrainConfig
from rdbot.protocol.decoder import DecoderStats
from rdbot.protocol.sensed import Sensed, TelemetryEdge
from rdbot.vocab import Request

_OVERDUE_PERIODS = 1.5  # no telemetry for this many periods: a packet was lost


class Intake:
    """Telemetry in, and the state of the line; see the module docstring."""

    __slots__ = ("_edge", "feed", "_period", "_loss_s", "last", "heard_at", "lost", "started_at")

    def __init__(self, config: BrainConfig) -> None:
        self._edge = TelemetryEdge(config.telemetry_period_s)  # the wire's edge: past it, SI units
        # feed(chunk, now): the packets `chunk` completes, in SI units (not yet taken: see `take`); the
        # edge's own method, no call between (every packet).
        self.feed: Callable[[bytes, float], list[Sensed]] = self._edge.feed
        self._period = config.telemetry_period_s
        self._loss_s = config.telemetry_loss_s
        self.last: Sensed | None = None  # the last valid telemetry packet
        self.heard_at: float | None = None  # when it came
        self.lost = False  # no valid telemetry for telemetry_loss_s
        self.started_at: float | None = None  # the first tick

    def take(self, packet: Sensed, now: float) -> Sensed | None:
        """`packet` arrived at `now`: it becomes the last one; the one before it (None for the first)."""
        previous = self.last
        self.last = packet
        self.heard_at = now
        return previous

    def back(self) -> bool:
        """Whether the link was lost until the packet just taken (it is not any more)."""
        if not self.lost:
            return False
        self.lost = False
        return True

    def silence(self, now: float) -> float | None:
        """Seconds without valid telemetry when the link is found lost at `now` (once per loss), else None."""
        assert self.started_at is not None
        heard = self.started_at if self.heard_at is None else self.heard_at
        if self.lost or now - heard < self._loss_s:
            return None
        self.lost = True
        return now - heard

    def overdue(self, now: float) -> bool:
        """Whether a telemetry packet is overdue: lost, its distance not yet in the estimate."""
        heard = self.heard_at
        return heard is not None and now - heard > _OVERDUE_PERIODS * self._period

    def age_s(self, now: float) -> float | None:
        """Seconds since the last valid packet, None before the first."""
        return None if self.heard_at is None else now - self.heard_at

    @property
    def stats(self) -> DecoderStats:
        """The decoder's counters (packets, CRC failures, dropped bytes)."""
        return self._edge.stats

    @property
    def implausible(self) -> int:
        """Telemetry packets the wire's edge dropped as moving or turning more than the robot can."""
        return self._edge.implausible


def refusal(request: object) -> str | None:
    """Why `request` cannot go to the mission at all (not a `Request` value), or None."""
    if isinstance(request, Request):
        return None
    return f"a request must be a Request value, got {type(request).__name__}"
