"""A columnar batch of decoded packets (`Decoder.feed_batch`): one numpy array per field, a row a packet.

A large buffer (a recording, a capture) holds thousands of packets, and building a Python value
for each is most of what decoding it costs (bench/protocol.py: "bound: only building the
packets"). A `Batch` holds the same packets as columns read straight from their bytes (one gather
of every packet's bytes, a structured view over them), and builds the values only when asked
(`packets()`). `rdbot wire decode` reads captures and recordings this way (`protocol.capture`,
`record.wire`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from rdbot.protocol._bulk import records
from rdbot.protocol.packets import (
    CHECKED_COMMAND_HEADER,
    CHECKED_TELEMETRY_HEADER,
    Action,
    CheckedTelemetry,
    Command,
    Event,
    Telemetry,
)
from rdbot.unchecked import unchecked

if TYPE_CHECKING:
    from rdbot.protocol.decoder import DecoderStats

# Bytes 0-10 of either telemetry form (the CRC after them is checked already); byte 9 is read as
# its form reads it below. Bytes 0-5 of either command form.
_TELEMETRY_ROW = np.dtype([("header", "u1"), ("left", "u1"), ("right", "u1"), ("front", "u1"), ("back", "u1"),
                           ("imu_deg", "<i2"), ("button", "u1"), ("event", "u1"), ("distance_cm", "u1"),
                           ("battery", "u1")])
_COMMAND_ROW = np.dtype([("header", "u1"), ("action", "u1"), ("arg", "<i4")])


class _Kind:
    """What a batch of one direction reads: its row layout, checked header, columns and constructors."""

    def __init__(self, row: np.dtype, checked_header: int, types: tuple[type, type],
                 enums: Mapping[str, type]) -> None:
        self.row, self.checked_header, self.types = row, checked_header, types
        self.names = tuple(name for name in row.names if name != "header")
        self.new: tuple[Callable[..., Any], ...] = tuple(unchecked(t) for t in types)
        self.values = {name: np.array(tuple(enum), dtype=object) for name, enum in enums.items()}


_KINDS = {
    Telemetry: _Kind(_TELEMETRY_ROW, CHECKED_TELEMETRY_HEADER, (Telemetry, CheckedTelemetry),
                     {"event": Event}),
    Command: _Kind(_COMMAND_ROW, CHECKED_COMMAND_HEADER, (Command, Command), {"action": Action}),
}


class Batch:
    """The packets one `Decoder.feed_batch` call completed, in stream order, as columns (read-only
    numpy arrays).

    - `len(batch)`: the packets; `batch.names`: the columns;
    - `batch[name]`: a field's column, named as the packet's field: telemetry `left`, `right`,
      `front`, `back` (uint8 cm), `imu_deg` (int16), `button`, `event` (uint8, an `Event` value),
      `distance_cm` (int16: byte 9 as its form reads it, the seed's delta, the checked form's
      odometer), `battery` (uint8); commands `action` (uint8, an `Action` value), `arg` (int32);
    - `offsets`: the stream offset of each packet's header byte (int64);
    - `checked`: whether each packet is in the checked form (bool);
    - `types`: the packet classes of the seed and the checked form (`Telemetry`, `CheckedTelemetry`;
      `Command` twice);
    - `stats`: the decoder's counters after this chunk;
    - `packets()`: the values, equal to what `feed` returns for the same chunk (built once, kept).
    """

    __slots__ = ("offsets", "checked", "stats", "_kind", "_columns", "_packets")

    def __init__(self, kind: _Kind, offsets: np.ndarray, checked: np.ndarray, columns: dict[str, np.ndarray],
                 stats: DecoderStats, packets: list[Any] | None) -> None:
        self._kind, self._columns, self._packets = kind, columns, packets
        self.offsets, self.checked, self.stats = offsets, checked, stats

    def __len__(self) -> int:
        return len(self.offsets)

    def __getitem__(self, name: str) -> np.ndarray:
        column = self._columns.get(name)
        if column is None:
            raise KeyError(f"a {self._kind.types[0].__name__} batch has the columns {', '.join(self.names)};"
                           f" got {name!r}")
        return column

    @property
    def names(self) -> tuple[str, ...]:
        """The columns, in the order of the packet's fields."""
        return self._kind.names

    @property
    def types(self) -> tuple[type, type]:
        """The packet classes of the seed and the checked form."""
        return self._kind.types

    def packets(self) -> list[Any]:
        """The packets as values (`Telemetry`, `CheckedTelemetry` or `Command`), built on the first call."""
        if self._packets is None:
            self._packets = _values(self)
        return self._packets


def read(kind: type, buf: bytes, starts: np.ndarray | list[int], base: int, stats: DecoderStats,
         packets: list[Any] | None = None) -> Batch:
    """The batch of the packets whose headers are at `starts` in `buf` (valid packets: the decoder
    found them), `buf[0]` being at stream offset `base`; `packets` their values if already built."""
    shape = _KINDS[kind]
    starts = np.asarray(starts, dtype=np.int64)
    rows = records(buf, starts, shape.row.itemsize).view(shape.row)
    checked = rows["header"] == shape.checked_header
    columns = {name: rows[name] for name in shape.names}
    if kind is Telemetry:
        ninth = columns["distance_cm"]
        columns["distance_cm"] = np.where(checked, ninth, ninth.view(np.int8))
    offsets = starts + base
    for array in (offsets, checked, *columns.values()):
        array.flags.writeable = False  # a value: what `packets()` builds stays what the rows say
    return Batch(shape, offsets, checked, columns, stats, packets)


def _values(batch: Batch) -> list[Any]:
    """The batch's packets, built a column at a time (`tolist`, then the unchecked constructors by `map`)."""
    kind, checked = batch._kind, batch.checked
    columns = [kind.values[name][batch[name]] if name in kind.values else batch[name] for name in kind.names]
    new_seed, new_checked = kind.new
    if new_seed is new_checked or not checked.any() or checked.all():
        new = new_checked if len(checked) and checked[0] else new_seed
        return list(map(new, *(column.tolist() for column in columns)))
    out = np.empty(len(batch), dtype=object)
    for mask, new in ((~checked, new_seed), (checked, new_checked)):
        out[mask] = list(map(new, *(column[mask].tolist() for column in columns)))
    return out.tolist()
