"""The decoder's bulk path (large chunks, numpy) against its loop (small chunks), byte for byte."""

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.protocol import Action, CheckedTelemetry, Command, Decoder, Event, Form, Telemetry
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


def _decoded(data: bytes, kind: type, chunk: int) -> tuple:
    """Everything a decoder says about `data` fed `chunk` bytes at a time (and the last byte alone)."""
    decoder = Decoder(kind)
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
