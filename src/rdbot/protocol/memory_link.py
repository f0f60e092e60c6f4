"""An in-memory link pair that models the UART's line rate on a virtual clock, with seeded faults."""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rdbot.protocol.links import DEFAULT_BAUD, LinkError, _Closing

BITS_PER_BYTE = 10  # 8N1: a start bit, 8 data bits, a stop bit
_SPEC_HELP = "expected comma-separated drop=RATE, flip=RATE, cut=START+LENGTH (rates 0..1, seconds)"


@dataclass(frozen=True, slots=True)
class LinkFaults:
    """What goes wrong on the line, per direction.

    - drop_rate: probability that a byte is lost;
    - flip_rate: probability that a bit of a byte that arrives is inverted (the bit error rate);
    - cuts: (start_s, length_s) intervals of virtual time during which everything sent is lost.
    """

    drop_rate: float = 0.0
    flip_rate: float = 0.0
    cuts: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        for name in ("drop_rate", "flip_rate"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be a probability in 0..1, got {value!r}")
        cuts = []
        for cut in self.cuts:
            try:
                start, length = (float(v) for v in cut)
            except (TypeError, ValueError):
                raise ValueError(f"each cut must be (start_s, length_s), got {cut!r}") from None
            if not (math.isfinite(start) and math.isfinite(length) and length > 0):
                raise ValueError(f"a cut needs a finite start and a length > 0 s, got {cut!r}")
            cuts.append((start, length))
        object.__setattr__(self, "cuts", tuple(cuts))


def parse_faults(spec: str) -> LinkFaults:
    """Faults from text such as "drop=0.01,flip=0.001,cut=30+5" (cut may repeat); "" or "none": none."""
    text = spec.strip()
    if text.lower() in ("", "none"):
        return LinkFaults()
    rates: dict[str, float] = {}
    cuts = []
    for item in text.split(","):
        key, sep, value = (part.strip() for part in item.partition("="))
        start, plus, length = value.partition("+")
        if key in rates:
            raise ValueError(f"fault spec {spec!r}: {key} is given twice; give it once (only cut may repeat)")
        try:
            if key in ("drop", "flip") and sep:
                rates[key] = float(value)
            elif key == "cut" and plus:
                cuts.append((float(start), float(length)))
            else:
                raise ValueError(f"unknown item {item.strip()!r}")
        except ValueError as exc:
            raise ValueError(f"fault spec {spec!r}: bad item {item.strip()!r}; {_SPEC_HELP}") from exc
    for key, rate in rates.items():
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f"fault spec {spec!r}: {key} must be a probability in 0..1, got {rate}")
    try:
        return LinkFaults(rates.get("drop", 0.0), rates.get("flip", 0.0), tuple(cuts))
    except ValueError as exc:
        raise ValueError(f"fault spec {spec!r}: {exc}") from None


@dataclass(frozen=True, slots=True)
class LineStats:
    """Bytes one end has sent, and what the line did to them (cut bytes count as dropped)."""

    bytes_sent: int = 0
    bytes_dropped: int = 0
    bytes_flipped: int = 0


class _Line:
    """One direction: bytes serialised back to back at the line rate, faults applied as they are sent."""

    def __init__(self, clock: Callable[[], float], baud: int, faults: LinkFaults,
                 rng: np.random.Generator) -> None:
        self._clock = clock
        self._byte_time = BITS_PER_BYTE / baud
        self._faults = faults
        self._rng = rng
        self._free_at = -math.inf  # when the transmitter finishes what it was given
        self._queue: deque[tuple[list[float], bytes]] = deque()  # (arrival time of each byte, bytes)
        self._sent = self._dropped = self._flipped = 0

    @property
    def stats(self) -> LineStats:
        return LineStats(self._sent, self._dropped, self._flipped)

    def send(self, data: bytes) -> None:
        count = len(data)
        if not count:
            return
        start = max(self._clock(), self._free_at)
        self._free_at = start + count * self._byte_time
        self._sent += count
        byte_time = self._byte_time
        faults = self._faults
        if not (faults.drop_rate or faults.flip_rate or faults.cuts):  # a perfect line: every byte arrives
            # the same floats as the numpy arithmetic below, without its overhead on a short packet
            self._queue.append(([start + byte_time * k + byte_time for k in range(count)], data))
            return
        sent_at = start + byte_time * np.arange(count)
        payload = np.frombuffer(data, dtype=np.uint8).copy()
        keep = np.ones(count, dtype=bool)
        if faults.drop_rate:
            keep &= self._rng.random(count) >= faults.drop_rate
        for cut_start, cut_length in faults.cuts:
            keep &= (sent_at < cut_start) | (sent_at >= cut_start + cut_length)
        if faults.flip_rate:
            masks = np.packbits(self._rng.random((count, 8)) < faults.flip_rate, axis=1)[:, 0]
            payload ^= masks
            self._flipped += int(np.count_nonzero(masks[keep]))
        self._dropped += count - int(np.count_nonzero(keep))
        if keep.any():
            self._queue.append(((sent_at + byte_time)[keep].tolist(), payload[keep].tobytes()))

    @property
    def next_arrival_s(self) -> float:
        """When the oldest chunk still in flight has arrived whole (inf if none is)."""
        return self._queue[0][0][-1] if self._queue else math.inf

    def receive(self) -> bytes:
        if not self._queue:
            return b""
        now = self._clock()
        out = []
        while self._queue:
            arrivals, data = self._queue[0]
            arrived = len(data) if arrivals[-1] <= now else bisect_right(arrivals, now)
            if arrived == len(data):
                out.append(data)
                self._queue.popleft()
                continue
            if arrived:
                out.append(data[:arrived])
                self._queue[0] = (arrivals[arrived:], data[arrived:])
            break
        return b"".join(out)


class MemoryLink(_Closing):
    """One end of an in-memory pair: what it writes reaches the other end after the line time."""

    def __init__(self, outgoing: _Line, incoming: _Line) -> None:
        self._outgoing = outgoing
        self._incoming = incoming
        self._closed = False

    @property
    def stats(self) -> LineStats:
        """What this end has sent and what the line did to it."""
        return self._outgoing.stats

    def write(self, data: bytes) -> None:
        """Queue `data` on the line; it arrives byte by byte, 10 bits a byte at the baud rate."""
        self._check_open()
        self._outgoing.send(bytes(data))

    def read(self) -> bytes:
        """The bytes whose last bit has arrived by the clock's current time."""
        if self._closed:  # `_check_open`, inline: read runs every step of a simulation
            self._check_open()
        return self._incoming.receive()

    @property
    def next_arrival_s(self) -> float:
        """When the next bytes written to this end will have arrived (inf if none are on their way):
        event-stepped simulation steps to that moment."""
        return self._incoming.next_arrival_s

    def close(self) -> None:
        """Stop using this end (idempotent)."""
        self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise LinkError("this memory link end is closed")


def memory_pair(
    clock: Callable[[], float], *, baud: int = DEFAULT_BAUD, faults: LinkFaults | None = None, seed: int = 0
) -> tuple[MemoryLink, MemoryLink]:
    """Two linked ends on the virtual `clock` (seconds); `faults` hit both directions, seeded by `seed`."""
    if isinstance(baud, bool) or not isinstance(baud, int) or baud <= 0:
        raise ValueError(f"baud must be a positive integer (bits per second), got {baud!r}")
    faults = faults or LinkFaults()
    rng_ab, rng_ba = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    a_to_b = _Line(clock, baud, faults, rng_ab)
    b_to_a = _Line(clock, baud, faults, rng_ba)
    return MemoryLink(a_to_b, b_to_a), MemoryLink(b_to_a, a_to_b)
