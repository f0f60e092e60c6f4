"""The stream decoder: bytes in any chunking → packets in order, resynchronising after garbage."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

from rdbot.protocol.packets import Command, Telemetry, _parse_commands, _parse_telemetries, _Reject

P = TypeVar("P", Command, Telemetry)

_PARSERS: dict[type, Callable[[bytes, int, int, Callable[..., None]], _Reject | None]] = {
    Command: _parse_commands,
    Telemetry: _parse_telemetries,
}
_RUN = 256  # candidates checked per run of back-to-back headers


@dataclass(frozen=True, slots=True)
class DecoderStats:
    """What a decoder has seen so far.

    - bytes_in: every byte fed;
    - packets: packets returned;
    - dropped_bytes: bytes that belonged to no returned packet (garbage, rejected candidates);
    - crc_failures: telemetry candidates whose CRC-8 did not match;
    - unknown_actions: command candidates whose action byte is not 0..9;
    - invalid_fields: telemetry candidates with a good CRC but a button, event or battery out of range.
    Bytes of an incomplete packet at the end of the stream are pending, not yet counted as dropped.
    """

    bytes_in: int = 0
    packets: int = 0
    dropped_bytes: int = 0
    crc_failures: int = 0
    unknown_actions: int = 0
    invalid_fields: int = 0


class Decoder(Generic[P]):
    """Turns a byte stream into packets of one type: `Decoder(Telemetry)` or `Decoder(Command)`.

    `feed(chunk)` accepts chunks of any size and returns the packets completed so far, in order.
    It scans for the packet's header; a candidate that fails (CRC, unknown action, field out of
    range) is dropped and counted, and scanning resumes at the byte after its header, so a stray
    header byte inside garbage never swallows the real packet that follows. The packets returned
    depend only on the bytes, never on how they were chunked. It never raises on any bytes.
    Commands carry no checksum (SPEC §1): in garbage, a 0xAA followed by 0..9 reads as a command.
    """

    __slots__ = ("_header", "_size", "_parse", "_pending", "_offset", "_bytes", "_packets",
                 "_dropped", "_rejects")

    def __init__(self, packet_type: type[P]) -> None:
        if packet_type not in _PARSERS:
            raise TypeError(f"Decoder takes Telemetry or Command, got {packet_type!r}")
        self._header: int = packet_type.HEADER
        self._size: int = packet_type.SIZE
        self._parse = _PARSERS[packet_type]
        self._pending = b""
        self._offset = 0  # stream offset of self._pending[0]
        self._bytes = 0
        self._packets = 0
        self._dropped = 0
        self._rejects = dict.fromkeys(_Reject, 0)

    @property
    def stats(self) -> DecoderStats:
        """The counters so far, as a value."""
        return DecoderStats(
            bytes_in=self._bytes,
            packets=self._packets,
            dropped_bytes=self._dropped,
            crc_failures=self._rejects[_Reject.CRC],
            unknown_actions=self._rejects[_Reject.ACTION],
            invalid_fields=self._rejects[_Reject.FIELD],
        )

    @property
    def pending(self) -> int:
        """Bytes held back because they may begin a packet that the next chunk completes."""
        return len(self._pending)

    def feed(self, chunk: bytes) -> list[P]:
        """The packets completed by this chunk (any bytes-like object, any length), in order."""
        size = self._size
        if len(chunk) == size and not self._pending and type(chunk) is bytes and chunk[0] == self._header:
            packets: list[P] = []  # exactly one whole packet, as a live line mostly brings: no scan
            if self._parse(chunk, 0, 1, packets.append) is None:
                self._bytes += size
                self._packets += 1
                self._offset += size
                return packets
        return self._scan(chunk, None)

    def feed_located(self, chunk: bytes) -> list[tuple[int, P]]:
        """Like `feed`, each packet paired with the stream offset of its header byte."""
        offsets: list[int] = []
        packets = self._scan(chunk, offsets)
        return list(zip(offsets, packets, strict=True))

    def _scan(self, chunk: bytes, offsets: list[int] | None) -> list[P]:
        if type(chunk) is not bytes:
            chunk = bytes(memoryview(chunk))
        buf = self._pending + chunk if self._pending else chunk
        self._bytes += len(chunk)
        header, size, parse = self._header, self._size, self._parse
        header_byte = bytes((header,))
        find = buf.find
        last = len(buf) - size  # the last offset where a whole packet fits
        packets: list[P] = []
        append = packets.append
        rejects = self._rejects
        pos = dropped = 0
        while True:
            start = find(header, pos)
            if start < 0:
                dropped += len(buf) - pos
                pos = len(buf)
                break
            dropped += start - pos
            if start > last:
                pos = start
                break
            # Headers at start, start + size, ...: parse that whole run in one call.
            if start + size <= last and buf[start + size] == header:
                span = min(_RUN, (last - start) // size + 1)
                run = span - len(buf[start : start + span * size : size].lstrip(header_byte))
            else:
                run = 1
            before = len(packets)
            reject = parse(buf, start, run, append)
            parsed = len(packets) - before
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
