"""The decoder's bulk path: a large chunk scanned with numpy, every candidate checked at once.

The per-candidate loop (`_fast`) is right for a live line's 12-byte chunks; over a large chunk
(a recording, a replayed log) its Python steps per candidate dominate. Here the same answer is
found in a few array passes:

1. every offset of either header byte is a candidate; each one's CRC and fields are checked in
   bulk (the CRC byte by byte down the candidates' columns, a table lookup per column);
2. which valid candidates become packets is the decoder's greedy walk, which only accepted
   packets steer (a rejected candidate resumes at the next byte, before any later candidate):
   after a packet at v, the next is the first valid candidate at or after v + size;
3. a rejected candidate counts if no accepted packet covers it; the scan stops at the first
   candidate too close to the end to fit, as the loop does, the rest pending;
4. the packets are built a column at a time (`tolist`, then the unchecked constructors by `map`).

`scan` returns None when it cannot promise the loop's answer (forms whose sizes differ by more
than one byte, where a candidate that does not fit may precede one that does); the decoder then
uses the loop. The two are checked against each other byte for byte (tests/protocol).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from rdbot.protocol._fast import Frame, Reject
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    CHECKED_COMMAND_HEADER,
    CHECKED_TELEMETRY_HEADER,
    COMMAND_HEADER,
    CRC8_TABLE,
    TELEMETRY_HEADER,
    Action,
    CheckedTelemetry,
    Command,
    Event,
    Form,
    Telemetry,
)
from rdbot.unchecked import unchecked

_TABLE = np.frombuffer(bytes(CRC8_TABLE), dtype=np.uint8)
_OK, _CRC, _ACTION, _FIELD = range(4)
_REASONS = (None, Reject.CRC, Reject.ACTION, Reject.FIELD)
_LAST_ACTION = len(Action) - 1


class Scan(NamedTuple):
    """What a bulk scan of one buffer found (as the decoder's loop would)."""

    packets: list[Any]
    starts: list[int]  # the buffer offset of each packet's header
    pos: int  # bytes consumed: the rest is pending
    dropped: int
    rejects: dict[Reject, int]
    last: Form | None  # the form of the last packet


def _crc(rows: np.ndarray) -> np.ndarray:
    """The CRC-8 over each row (0 for a row that ends with its own good CRC)."""
    crc = np.zeros(len(rows), dtype=np.uint8)
    for column in rows.T:
        crc = _TABLE[crc ^ column]
    return crc


def _telemetry_codes(rows: np.ndarray) -> np.ndarray:
    button, event, battery = rows[:, 7], rows[:, 8], rows[:, 10]
    bad_fields = (button > 1) | (event > 2) | ((battery > 100) & (battery != BATTERY_UNKNOWN))
    return np.where(_crc(rows) != 0, _CRC, np.where(bad_fields, _FIELD, _OK))


def _command_codes(rows: np.ndarray) -> np.ndarray:
    return np.where(rows[:, 1] > _LAST_ACTION, _ACTION, _OK)


def _checked_command_codes(rows: np.ndarray) -> np.ndarray:
    return np.where(_crc(rows) != 0, _CRC, _command_codes(rows))


def _telemetry_builder(ninth: str, cls: type) -> Callable[[np.ndarray], list[Any]]:
    layout = np.dtype([("h", "u1"), ("left", "u1"), ("right", "u1"), ("front", "u1"), ("back", "u1"),
                       ("imu", "<i2"), ("button", "u1"), ("event", "u1"), ("ninth", ninth), ("battery", "u1"),
                       ("crc", "u1")])
    new, events = unchecked(cls), np.array(tuple(Event), dtype=object)

    def build(rows: np.ndarray) -> list[Any]:
        r = rows.view(layout).ravel()
        return list(map(new, r["left"].tolist(), r["right"].tolist(), r["front"].tolist(), r["back"].tolist(),
                        r["imu"].tolist(), r["button"].tolist(), events[r["event"]].tolist(),
                        r["ninth"].tolist(), r["battery"].tolist()))

    return build


def _command_builder(size: int) -> Callable[[np.ndarray], list[Any]]:
    layout = np.dtype([("h", "u1"), ("action", "u1"), ("arg", "<i4")] + [("crc", "u1")] * (size == 7))
    new, actions = unchecked(Command), np.array(tuple(Action), dtype=object)

    def build(rows: np.ndarray) -> list[Any]:
        r = rows.view(layout).ravel()
        return list(map(new, actions[r["action"]].tolist(), r["arg"].tolist()))

    return build


_BULK: dict[int, tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], list[Any]]]] = {
    TELEMETRY_HEADER: (_telemetry_codes, _telemetry_builder("i1", Telemetry)),
    CHECKED_TELEMETRY_HEADER: (_telemetry_codes, _telemetry_builder("u1", CheckedTelemetry)),
    COMMAND_HEADER: (_command_codes, _command_builder(6)),
    CHECKED_COMMAND_HEADER: (_checked_command_codes, _command_builder(7)),
}


def _rows(data: np.ndarray, starts: np.ndarray, size: int) -> np.ndarray:
    """The `size` bytes at each of `starts`, one row each (a fresh, contiguous array)."""
    return data[starts[:, None] + np.arange(size)]


def _chain(valid: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Indices into `valid` (sorted offsets) of the packets the greedy walk accepts."""
    following = np.searchsorted(valid, valid + sizes)  # the first valid candidate after each one's packet
    count = len(valid)
    if not count or (following == np.arange(1, count + 1)).all():
        return np.arange(count)
    chain, index, after = [], 0, following.tolist()
    while index < count:
        chain.append(index)
        index = after[index]
    return np.array(chain, dtype=np.int64)


def scan(buf: bytes, frames: Sequence[Frame]) -> Scan | None:
    """Scan all of `buf` as the decoder's loop does; None if the forms' sizes rule the bulk path out."""
    if max(f.size for f in frames) - min(f.size for f in frames) > 1:
        return None
    data = np.frombuffer(buf, dtype=np.uint8)
    end = len(buf)
    found = [np.flatnonzero(data == frame.header) for frame in frames]
    starts = np.concatenate(found)
    kinds = np.concatenate([np.full(len(f), k, dtype=np.int8) for k, f in enumerate(found)])
    order = np.argsort(starts, kind="stable")
    starts, kinds = starts[order], kinds[order]
    sizes = np.array([f.size for f in frames])[kinds]
    fit = int(np.searchsorted(~(starts + sizes <= end), True))  # sizes 1 apart: those that fit come first
    codes = np.zeros(fit, dtype=np.int8)
    for k, frame in enumerate(frames):
        mine = np.flatnonzero(kinds[:fit] == k)
        if len(mine):
            codes[mine] = _BULK[frame.header][0](_rows(data, starts[mine], frame.size))
    good = codes == _OK
    valid, valid_sizes, valid_kinds = starts[:fit][good], sizes[:fit][good], kinds[:fit][good]
    chain = _chain(valid, valid_sizes)
    accepted, accepted_sizes, accepted_kinds = valid[chain], valid_sizes[chain], valid_kinds[chain]
    bad, bad_codes = starts[:fit][~good], codes[~good]
    cover = np.searchsorted(accepted, bad, side="right") - 1  # the last accepted packet at or before
    covered = (cover >= 0) & (bad < accepted[cover] + accepted_sizes[cover]) if len(accepted) else \
        np.zeros(len(bad), dtype=bool)
    counted, counted_codes = bad[~covered], bad_codes[~covered]
    pos = max(int(accepted[-1] + accepted_sizes[-1]) if len(accepted) else 0,
              int(counted[-1]) + 1 if len(counted) else 0)
    late = starts[fit:]  # too close to the end to fit: the scan stops at the first one it reaches
    stop = int(np.searchsorted(late, pos))
    pos = int(late[stop]) if stop < len(late) else end
    tally = np.bincount(counted_codes, minlength=4)
    rejects = {reason: int(tally[code]) for code, reason in enumerate(_REASONS) if reason is not None}
    return Scan(_build(data, frames, accepted, accepted_kinds), accepted.tolist(), pos,
                pos - int(accepted_sizes.sum()), rejects,
                frames[int(accepted_kinds[-1])].form if len(accepted) else None)


def _build(data: np.ndarray, frames: Sequence[Frame], starts: np.ndarray, kinds: np.ndarray) -> list[Any]:
    """The packets at `starts` (of the forms `kinds`), in order."""
    parts = []
    for k, frame in enumerate(frames):
        mine = np.flatnonzero(kinds == k)
        if len(mine):
            parts.append((mine, _BULK[frame.header][1](_rows(data, starts[mine], frame.size))))
    if len(parts) == 1:
        return parts[0][1]
    out = np.empty(len(starts), dtype=object)
    for mine, packets in parts:
        out[mine] = packets
    return out.tolist()
