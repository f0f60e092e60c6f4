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
4. what is returned is where the packets start: `rdbot.protocol.batch` reads their fields from
   there a column at a time, and builds the values only if asked.

`scan` promises the loop's answer only for forms at most one byte apart in size (else a candidate
that does not fit may precede one that does): those of `_fast.FRAMES`, as a test asserts. The two
are checked against each other byte for byte (tests/protocol).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from rdbot.protocol._fast import Frame, Reject
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    CHECKED_COMMAND_HEADER,
    CHECKED_TELEMETRY_HEADER,
    COMMAND_HEADER,
    CRC8_PAIRS,
    CRC8_TABLE,
    TELEMETRY_HEADER,
    Action,
    Form,
)

_TABLE = np.frombuffer(bytes(CRC8_TABLE), dtype=np.uint8).astype(np.uint16)
_PAIRS = np.frombuffer(CRC8_PAIRS, dtype=np.uint8).astype(np.uint16)  # [crc << 8 ^ pair]: the CRC after it
_OK, _CRC, _ACTION, _FIELD = range(4)
_REASONS = (None, Reject.CRC, Reject.ACTION, Reject.FIELD)
_LAST_ACTION = len(Action) - 1


class Scan(NamedTuple):
    """What a bulk scan of one buffer found (as the decoder's loop would)."""

    starts: np.ndarray  # the buffer offset of each packet's header, in order (int64)
    pos: int  # bytes consumed: the rest is pending
    dropped: int
    rejects: dict[Reject, int]
    last: Form | None  # the form of the last packet


def _crc(rows: np.ndarray) -> np.ndarray:
    """The CRC-8 over each row (0 for a row that ends with its own good CRC): two bytes a lookup,
    down contiguous columns of big-endian byte pairs, the odd last byte alone."""
    even = rows.shape[1] & ~1
    crc = np.zeros(len(rows), dtype=np.uint16)
    for pair in np.ascontiguousarray(rows[:, :even].view(">u2").T):
        crc = _PAIRS.take(crc << 8 ^ pair)
    if even < rows.shape[1]:
        crc = _TABLE.take(crc ^ rows[:, even])
    return crc


def _telemetry_codes(rows: np.ndarray) -> np.ndarray:
    button, event, battery = rows[:, 7], rows[:, 8], rows[:, 10]
    bad_fields = (button > 1) | (event > 2) | ((battery > 100) & (battery != BATTERY_UNKNOWN))
    return np.where(_crc(rows) != 0, _CRC, np.where(bad_fields, _FIELD, _OK))


def _command_codes(rows: np.ndarray) -> np.ndarray:
    return np.where(rows[:, 1] > _LAST_ACTION, _ACTION, _OK)


def _checked_command_codes(rows: np.ndarray) -> np.ndarray:
    return np.where(_crc(rows) != 0, _CRC, _command_codes(rows))


_CODES: dict[int, Callable[[np.ndarray], np.ndarray]] = {
    TELEMETRY_HEADER: _telemetry_codes,
    CHECKED_TELEMETRY_HEADER: _telemetry_codes,
    COMMAND_HEADER: _command_codes,
    CHECKED_COMMAND_HEADER: _checked_command_codes,
}


def records(buf: bytes, starts: np.ndarray, size: int) -> np.ndarray:
    """The `size` bytes at each of `starts` in `buf`, one opaque record each (a fresh array, to view
    as a layout): gathered from a view of `buf` with a record at every byte offset, one copy each
    (a structured dtype's gather would copy field by field, ten times slower)."""
    opaque = np.dtype((np.void, size))
    every = np.ndarray((max(0, len(buf) - size + 1),), dtype=opaque, buffer=buf, strides=(1,))
    return every[starts]


def _rows(buf: bytes, starts: np.ndarray, size: int) -> np.ndarray:
    """The `size` bytes at each of `starts`, one row each."""
    return records(buf, starts, size).view(np.uint8).reshape(len(starts), size)


def _chain(valid: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Indices into `valid` (sorted offsets) of the packets the greedy walk accepts."""
    count = len(valid)
    if (valid[1:] >= valid[:-1] + sizes[:-1]).all():  # none overlaps the next (a clean stream): all of them
        return np.arange(count)
    following = np.searchsorted(valid, valid + sizes)  # the first valid candidate after each one's packet
    chain, index, after = [], 0, following.tolist()
    while index < count:
        chain.append(index)
        index = after[index]
    return np.array(chain, dtype=np.int64)


def _codes(buf: bytes, frames: Sequence[Frame], starts: np.ndarray, kinds: np.ndarray) -> np.ndarray:
    """Each candidate's verdict (`_OK`, `_CRC`, ...): at once when the forms are read alike (one size,
    one check: the two telemetry forms), else form by form."""
    checks = [_CODES[frame.header] for frame in frames]
    if len({frame.size for frame in frames}) == 1 and len(set(checks)) == 1:
        return checks[0](_rows(buf, starts, frames[0].size))
    codes = np.zeros(len(starts), dtype=np.int8)
    for k, (frame, check) in enumerate(zip(frames, checks, strict=True)):
        mine = np.flatnonzero(kinds == k)
        if len(mine):
            codes[mine] = check(_rows(buf, starts[mine], frame.size))
    return codes


def scan(buf: bytes, frames: Sequence[Frame]) -> Scan:
    """Scan all of `buf` as the decoder's loop does (`frames` at most a byte apart in size)."""
    data = np.frombuffer(buf, dtype=np.uint8)
    end = len(buf)
    kind_of = np.full(256, -1, dtype=np.int8)  # by byte: the index in `frames` of the form it heads
    for k, frame in enumerate(frames):
        kind_of[frame.header] = k
    kinds = kind_of.take(data)
    starts = np.flatnonzero(kinds >= 0)
    kinds = kinds.take(starts)
    sizes = np.array([f.size for f in frames]).take(kinds)
    fit = int(np.searchsorted(~(starts + sizes <= end), True))  # sizes 1 apart: those that fit come first
    codes = _codes(buf, frames, starts[:fit], kinds[:fit])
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
    return Scan(accepted, pos, pos - int(accepted_sizes.sum()), rejects,
                frames[int(accepted_kinds[-1])].form if len(accepted) else None)

