"""The stream decoder: bytes in any chunking → packets in order, resynchronising after garbage."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from rdbot.protocol._fast import FRAMES, Frame, Reject, refusing
from rdbot.protocol.packets import Command, Form, Telemetry

P = TypeVar("P", Command, Telemetry)
_RUN = 256  # candidates checked per run of back-to-back headers
_BULK_BYTES = 512  # a buffer this long or longer is scanned by the bulk path (`_bulk`), with numpy


@dataclass(frozen=True, slots=True)
class DecoderStats:
    """What a decoder has seen so far.

    - bytes_in: every byte fed;
    - packets: packets returned;
    - dropped_bytes: bytes that belonged to no returned packet (garbage, rejected candidates);
    - crc_failures: telemetry or checked command candidates whose CRC-8 did not match;
    - unknown_actions: command candidates whose action byte is not 0..9;
    - invalid_fields: telemetry candidates with a good CRC but a button, event or battery out of range;
    - seed_refused: valid seed-form packets refused by a latched decoder (`Decoder(..., latch=True)`).
    Bytes of an incomplete packet at the end of the stream are pending, not yet counted as dropped.
    """

    bytes_in: int = 0
    packets: int = 0
    dropped_bytes: int = 0
    crc_failures: int = 0
    unknown_actions: int = 0
    invalid_fields: int = 0
    seed_refused: int = 0


class Decoder(Generic[P]):
    """Turns a byte stream into packets of one direction: `Decoder(Telemetry)` or `Decoder(Command)`.

    Both forms of that direction are read (docs/wire.md): a command decoder returns `Command`s from
    0xAA and 0xAC packets, a telemetry decoder `Telemetry` (0xBB) and `CheckedTelemetry` (0xBC);
    `last_form` is the form of the last packet returned. `feed(chunk)` accepts chunks of any size
    and returns the packets completed so far, in order. It scans for either header; a candidate
    that fails (CRC, unknown action, field out of range) is dropped and counted, and scanning
    resumes at the byte after its header, so a stray header byte inside garbage never swallows the
    real packet that follows. The packets returned depend only on the bytes, never on how they
    were chunked. It never raises on any bytes. Seed commands carry no checksum (SPEC §1): in
    garbage, a 0xAA followed by 0..9 reads as a command; a checked one must also match its CRC-8.

    `latch=True` (the base's decoder) closes that: once it has returned one checked packet, it
    refuses the seed form for good. A seed-form packet after that is dropped and counted
    (`seed_refused`) like any rejected candidate, the scan resuming at the byte after its header;
    one that is not valid anyway keeps its own reason. Before the first checked packet both forms
    are read, as without the latch. A latching decoder keeps to the per-candidate loop (the bulk
    path cannot know where, inside a large buffer, the latch closes).
    """

    __slots__ = ("_frames", "_by_header", "_one_size", "_singles", "_pending", "_offset", "_bytes",
                 "_packets", "_dropped", "_rejects", "_form",
                 "_bulk", "_latch_form")

    def __init__(self, packet_type: type[P], *, latch: bool = False) -> None:
        frames = FRAMES.get(packet_type)
        if frames is None:
            raise TypeError(f"Decoder takes Telemetry or Command, got {packet_type!r}")
        self._frames = frames
        # `feed` parses a chunk of exactly one packet of this size without a scan (the seed form's size).
        self._one_size = frames[0].size
        self._bulk = not latch
        # The form whose first packet closes the latch (None: no latch, or closed already).
        self._latch_form = Form.CHECKED if latch else None
        self._tables(frames)
        self._pending = b""
        self._offset = 0  # stream offset of self._pending[0]
        self._bytes = 0
        self._packets = 0
        self._dropped = 0
        self._rejects = dict.fromkeys(Reject, 0)
        self._form: Form | None = None

    @property
    def stats(self) -> DecoderStats:
        """The counters so far, as a value."""
        return DecoderStats(
            bytes_in=self._bytes,
            packets=self._packets,
            dropped_bytes=self._dropped,
            crc_failures=self._rejects[Reject.CRC],
            unknown_actions=self._rejects[Reject.ACTION],
            invalid_fields=self._rejects[Reject.FIELD],
            seed_refused=self._rejects[Reject.SEED],
        )

    @property
    def latched(self) -> bool:
        """Whether this decoder refuses the seed form now (`latch=True`, after a checked packet)."""
        return self._latch_form is None and not self._bulk

    @property
    def pending(self) -> int:
        """Bytes held back because they may begin a packet that the next chunk completes."""
        return len(self._pending)

    @property
    def last_form(self) -> Form | None:
        """The form of the last packet returned (None before the first)."""
        return self._form

    def _tables(self, frames: tuple[Frame, ...]) -> None:
        """The lookup tables by header byte of the frames read now."""
        by_header: list[Frame | None] = [None] * 256
        for frame in frames:
            by_header[frame.header] = frame
        self._by_header = tuple(by_header)
        # The latch's closing form never takes the no-scan path: the scan closes the latch.
        size, closing = self._one_size, self._latch_form
        self._singles = tuple(None if f is None or f.size != size or f.form is closing else (f.parse, f.form)
                              for f in by_header)

    def _close_latch(self) -> tuple[Frame | None, ...]:
        """Refuse the seed form from now on; the new header table."""
        self._latch_form = None
        self._tables(tuple(refusing(f) if f.form is Form.SEED else f for f in self._frames))
        return self._by_header

    def feed(self, chunk: bytes) -> list[P]:
        """The packets completed by this chunk (any bytes-like object, any length), in order."""
        if not self._pending and type(chunk) is bytes and len(chunk) == self._one_size:
            # Exactly one whole packet, as a live line mostly brings: parsed without the scan (inlined
            # here, not `_one`: a call is a tenth of the time of a packet).
            one = self._singles[chunk[0]]
            if one is not None:
                parse, form = one
                packets: list[P] = []
                if parse(chunk, 0, 1, packets.append) is None:
                    self._bytes += self._one_size
                    self._packets += 1
                    self._offset += self._one_size
                    self._form = form
                    return packets
        return self._scan(chunk, None)

    def feed_located(self, chunk: bytes) -> list[tuple[int, P]]:
        """Like `feed`, each packet paired with the stream offset of its header byte."""
        if type(chunk) is bytes and chunk and not self._pending:
            offset = self._offset
            one = self._one(chunk)
            if one is not None:
                return [(offset, one[0])]
        offsets: list[int] = []
        packets = self._scan(chunk, offsets)
        return list(zip(offsets, packets, strict=True))

    def _one(self, chunk: bytes) -> list[P] | None:
        """A chunk that is exactly one valid packet, as a live line mostly brings, parsed without the scan."""
        frame = self._by_header[chunk[0]]
        if frame is None or len(chunk) != frame.size:
            return None
        packets: list[P] = []
        if frame.parse(chunk, 0, 1, packets.append) is not None:
            return None
        self._bytes += frame.size
        self._packets += 1
        self._offset += frame.size
        self._form = frame.form
        if frame.form is self._latch_form:
            self._close_latch()
        return packets

    def _scan(self, chunk: bytes, offsets: list[int] | None) -> list[P]:
        if type(chunk) is not bytes:
            chunk = bytes(memoryview(chunk))
        buf = self._pending + chunk if self._pending else chunk
        self._bytes += len(chunk)
        if len(buf) >= _BULK_BYTES and self._bulk:
            found = _bulk().scan(buf, self._frames)
            if found is not None:
                return self._took(buf, found, offsets)
        end = len(buf)
        find, by_header = buf.find, self._by_header
        # The next offset of each header at or after `pos` (end: none left), found again once passed.
        (first, second) = (frame.header for frame in self._frames)
        next_first, next_second = find(first), find(second)
        next_first = end if next_first < 0 else next_first
        next_second = end if next_second < 0 else next_second
        packets: list[P] = []
        append = packets.append
        rejects, closing = self._rejects, self._latch_form
        pos = dropped = 0
        while True:
            if next_first < pos:
                next_first = find(first, pos)
                if next_first < 0:
                    next_first = end
            if next_second < pos:
                next_second = find(second, pos)
                if next_second < 0:
                    next_second = end
            start = next_first if next_first < next_second else next_second
            dropped += start - pos
            if start == end:
                pos = end
                break
            header, size, form, parse = by_header[buf[start]]
            last = end - size  # the last offset where a whole packet of this form fits
            if start > last:
                pos = start
                break
            # Headers at start, start + size, ...: parse that whole run in one call.
            if start + size <= last and buf[start + size] == header:
                span = min(_RUN, (last - start) // size + 1)
                run = span - len(buf[start : start + span * size : size].lstrip(bytes((header,))))
            else:
                run = 1
            before = len(packets)
            reject = parse(buf, start, run, append)
            parsed = len(packets) - before
            if parsed:
                self._form = form
                if form is closing:
                    by_header, closing = self._close_latch(), None
            if offsets is not None:
                offsets.extend(range(self._offset + start, self._offset + start + parsed * size, size))
            pos = start + parsed * size
            if reject is not None:
                rejects[reject] += 1
                dropped += 1
                pos += 1
        self._packets += len(packets)
        self._dropped += dropped
        self._offset += pos
        self._pending = buf[pos:]
        return packets

    def _took(self, buf: bytes, found: Any, offsets: list[int] | None) -> list[P]:
        """Account for what the bulk path found in `buf` (a `_bulk.Scan`), as the loop does."""
        if offsets is not None:
            offsets.extend(self._offset + start for start in found.starts)
        for reason, count in found.rejects.items():
            self._rejects[reason] += count
        if found.last is not None:
            self._form = found.last
        self._packets += len(found.packets)
        self._dropped += found.dropped
        self._offset += found.pos
        self._pending = buf[found.pos:]
        return found.packets


def _bulk() -> Any:
    """The bulk path's module, imported on the first large chunk (it needs numpy; a live line never does)."""
    from rdbot.protocol import _bulk

    return _bulk
