"""The decoder's bulk path (large chunks, numpy) against its loop (small chunks), byte for byte."""

import dataclasses
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.protocol import Action, CheckedTelemetry, Command, Decoder, Event, Form, Telemetry
from rdbot.protocol._fast import FRAMES
from rdbot.protocol.capture import batch_fields
from rdbot.protocol.decoder import _BULK_BYTES

RNG = random.Random(17)
TELEMETRY = [Telemetry(RNG.randrange(256), RNG.randrange(256), RNG.randrange(256), RNG.randrange(256),
                       RNG.randrange(-32768, 32768), RNG.randrange(2), Event(RNG.randrange(3)),
                       RNG.randrange(-128, 128), RNG.choice((255, RNG.randrange(101)))) for _ in range(40)]
COMMANDS = [Command(Action(RNG.randrange(10)), RNG.choice((0, RNG.randrange(-(2**31), 2**31))))
            for _ in range(40)]
PIECES = st.one_of(
    st.binary(max_size=30),
    st.sampled_from([p.to_bytes() for p in TELEMETRY]),
    st.sampled_from([CheckedTelemetry(p.left, p.right, p.front, p.back, p.imu_deg, p.button, p.event,
                                      p.delta_cm % 256, p.battery).to_bytes() for p in TELEMETRY]),
    st.sampled_from([c.to_bytes() for c in COMMANDS]),
    st.sampled_from([c.to_bytes(Form.CHECKED) for c in COMMANDS]),
    st.sampled_from([b"\xbb", b"\xbc", b"\xaa", b"\xac", bytes(range(256))]),
)


def _decoded(data: bytes, kind: type, chunk: int, *, latch: bool = False) -> tuple:
    """Everything a decoder says about `data` fed `chunk` bytes at a time (and the last byte alone)."""
    decoder = Decoder(kind, latch=latch)
    located = []
    body, last = data[:-1], data[-1:]
    for start in range(0, len(body), chunk):
        located += decoder.feed_located(body[start : start + chunk])
    located += decoder.feed_located(last)
    return located, decoder.stats, decoder.pending, decoder.last_form


@settings(max_examples=80, deadline=None)
@given(st.lists(PIECES, min_size=1, max_size=200), st.sampled_from([Telemetry, Command]))
def test_a_large_chunk_decodes_exactly_as_small_ones(pieces, kind):
    piece = b"".join(pieces) or b"\xbb"
    data = piece * (1 + _BULK_BYTES // len(piece))  # long enough for at least one bulk scan
    whole = _decoded(data, kind, len(data))
    assert whole == _decoded(data, kind, 7)
    assert whole[1].bytes_in == len(data)


def test_a_large_chunk_of_packets_is_read_whole_with_its_counters():
    data = b"\x00\xbb" + b"".join(p.to_bytes() for p in TELEMETRY) * 30 + b"\xbb\x01"
    decoder = Decoder(Telemetry)
    assert decoder.feed(data) == TELEMETRY * 30
    assert (decoder.stats.packets, decoder.pending, decoder.last_form) == (1200, 2, Form.SEED)
    assert decoder.stats.dropped_bytes + decoder.stats.crc_failures >= 2


def test_every_direction_s_forms_are_at_most_a_byte_apart_as_the_bulk_path_needs():
    for frames in FRAMES.values():
        assert max(f.size for f in frames) - min(f.size for f in frames) <= 1


def _columns_match_packets(batch) -> None:
    """Every column of `batch` holds, row by row, the fields of the packet that row is (and
    `batch_fields`, what `rdbot wire decode` prints, says the same by name)."""
    packets = batch.packets()
    assert len(packets) == len(batch) == len(batch.offsets) == len(batch.checked)
    for row, (packet, fields) in enumerate(zip(packets, batch_fields(batch), strict=True)):
        assert type(packet) is batch.types[int(batch.checked[row])]
        values = {field.name: getattr(packet, field.name) for field in dataclasses.fields(packet)}
        assert [int(batch[name][row]) for name in batch.names] == list(values.values())
        assert fields == {name: getattr(value, "name", value) for name, value in values.items()}


def _batched(data: bytes, kind: type, chunk: int, *, latch: bool = False) -> tuple:
    """`_decoded`, through `feed_batch`: the packets of each batch's rows, with their offsets."""
    decoder = Decoder(kind, latch=latch)
    located = []
    body, last = data[:-1], data[-1:]
    for piece in [body[start : start + chunk] for start in range(0, len(body), chunk)] + [last]:
        batch = decoder.feed_batch(piece)
        _columns_match_packets(batch)
        assert batch.stats == decoder.stats
        located += zip(batch.offsets.tolist(), batch.packets(), strict=True)
    return located, decoder.stats, decoder.pending, decoder.last_form


@settings(max_examples=60, deadline=None)
@given(st.lists(PIECES, min_size=1, max_size=200), st.sampled_from([Telemetry, Command]),
       st.sampled_from([7, 600, 1 << 20]))
def test_a_batch_holds_exactly_what_feed_returns_for_any_chunking(pieces, kind, chunk):
    piece = b"".join(pieces) or b"\xbb"
    data = piece * (1 + _BULK_BYTES // len(piece))
    assert _batched(data, kind, chunk) == _decoded(data, kind, 7)


def test_a_latching_decoder_batches_as_it_feeds():
    heard = b"".join(c.to_bytes(Form.CHECKED) for c in COMMANDS[:3])
    data = heard + b"".join(c.to_bytes() for c in COMMANDS) * 20  # seed commands after the latch closed
    batched = _batched(data, Command, len(data), latch=True)
    assert batched == _decoded(data, Command, 7, latch=True)
    located, stats, _, _ = batched
    assert [offset for offset, _ in located] == [0, 7, 14]
    assert stats.seed_refused == len(COMMANDS) * 20


def test_a_batch_of_mixed_forms_reads_byte_9_as_each_form_does():
    seed = Telemetry(1, 2, 3, 4, -5, 1, Event.OBSTACLE, -7, 255)
    checked = CheckedTelemetry(1, 2, 3, 4, -5, 1, Event.OBSTACLE, 249, 50)
    batch = Decoder(Telemetry).feed_batch((seed.to_bytes() + checked.to_bytes()) * 40)
    assert batch["distance_cm"].tolist()[:2] == [-7, 249]
    assert batch.checked.tolist()[:2] == [False, True]
    assert batch.packets()[:2] == [seed, checked]
    _columns_match_packets(batch)
    with pytest.raises(ValueError, match="read-only"):
        batch["left"][0] = 9


def test_an_empty_batch_has_empty_columns_and_names_its_columns_when_asked_for_another():
    batch = Decoder(Command).feed_batch(b"\x00" * 1000)
    assert (len(batch), batch.packets(), batch["arg"].tolist()) == (0, [], [])
    assert batch.stats.dropped_bytes == 1000
    with pytest.raises(KeyError, match="the columns action, arg; got 'left'"):
        batch["left"]
