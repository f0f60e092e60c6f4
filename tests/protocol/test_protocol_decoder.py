"""The stream decoder: any chunking, garbage and stray headers, damaged packets, never an exception."""

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.protocol import (
    Action,
    CheckedTelemetry,
    Command,
    Decoder,
    DecoderStats,
    Event,
    Form,
    ProtocolError,
    Telemetry,
    crc8,
)

SETTINGS = settings(max_examples=60, deadline=None)


def random_telemetry(rng: random.Random) -> Telemetry:
    return Telemetry(
        rng.randrange(256), rng.randrange(256), rng.randrange(256), rng.randrange(256),
        rng.randrange(-32768, 32768), rng.randrange(2), Event(rng.randrange(3)), rng.randrange(-128, 128),
        rng.choice((255, rng.randrange(101))),
    )


def checked_twin(packet: Telemetry) -> CheckedTelemetry:
    """The same readings in the checked form, the delta's byte read as an odometer."""
    return CheckedTelemetry(packet.left, packet.right, packet.front, packet.back, packet.imu_deg,
                            packet.button, packet.event, packet.delta_cm % 256, packet.battery)


RNG = random.Random(20)
PACKETS = [random_telemetry(RNG) for _ in range(6000)]  # 72 KB: more than one 64 KiB chunk
STREAM = b"".join(p.to_bytes() for p in PACKETS)
COMMANDS = [Command(Action(RNG.randrange(10)), RNG.randrange(-(2**31), 2**31)) for _ in range(500)]


# Each direction's forms: header -> (size, the class whose from_bytes reads it).
FORMS = {
    Telemetry: {0xBB: (12, Telemetry), 0xBC: (12, CheckedTelemetry)},
    Command: {0xAA: (6, Command), 0xAC: (7, Command)},
}


def reference_decode(data: bytes, kind: type) -> list:
    """The decoder's rule, one byte at a time: at either header try a packet, else move one byte on.

    A header whose packet does not fit in what is left ends the stream (the decoder keeps it pending).
    """
    out, i = [], 0
    forms = FORMS[kind]
    while i < len(data):
        if data[i] in forms:
            size, parser = forms[data[i]]
            if i + size > len(data):
                break
            try:
                out.append(parser.from_bytes(data[i : i + size]))
                i += size
                continue
            except ProtocolError:
                pass
        i += 1
    return out


def feed_in_chunks(decoder: Decoder, data: bytes, sizes: list[int]) -> list:
    out, pos, turn = [], 0, 0
    while pos < len(data):
        size = sizes[turn % len(sizes)]
        out += decoder.feed(data[pos : pos + size])
        pos += size
        turn += 1
    return out


def assert_accounts_balance(decoder: Decoder, size: int, largest: int | None = None) -> None:
    """Every byte is in a packet, dropped or pending (packets are `size` bytes, or up to `largest`)."""
    stats = decoder.stats
    rest = stats.dropped_bytes + decoder.pending
    assert stats.packets * size + rest <= stats.bytes_in <= stats.packets * (largest or size) + rest


@SETTINGS
@given(st.lists(st.integers(1, 65536), min_size=1, max_size=20))
def test_any_chunking_gives_the_same_packets(sizes):
    decoder = Decoder(Telemetry)
    assert feed_in_chunks(decoder, STREAM, sizes) == PACKETS
    assert decoder.stats == DecoderStats(bytes_in=len(STREAM), packets=len(PACKETS))


def test_one_byte_at_a_time():
    decoder = Decoder(Telemetry)
    data = STREAM[: 12 * 300]
    assert feed_in_chunks(decoder, data, [1]) == PACKETS[:300]


def test_the_whole_stream_at_once():
    assert Decoder(Telemetry).feed(STREAM) == PACKETS


def test_truncated_tail_completes_in_the_next_chunk():
    decoder = Decoder(Telemetry)
    first = PACKETS[0].to_bytes() + PACKETS[1].to_bytes()[:5]
    assert decoder.feed(first) == [PACKETS[0]]
    assert decoder.pending == 5
    assert decoder.feed(PACKETS[1].to_bytes()[5:]) == [PACKETS[1]]
    assert decoder.pending == 0 and decoder.stats.dropped_bytes == 0


def garbage(rng: random.Random, header: int, follower: range) -> bytes:
    """Random bytes with stray headers in them; each stray header is followed by a byte in `follower`."""
    out = bytearray()
    for _ in range(rng.randrange(0, 30)):
        if rng.random() < 0.3:
            out += bytes((header, rng.choice(follower)))
        else:
            out.append(rng.choice([b for b in range(256) if b != header]))
    return bytes(out)


def test_garbage_with_stray_headers_between_telemetry_packets():
    rng = random.Random(7)
    data = b"".join(garbage(rng, 0xBB, range(256)) + p.to_bytes() for p in PACKETS[:2000])
    decoder = Decoder(Telemetry)
    assert feed_in_chunks(decoder, data, [1, 7, 13, 4096]) == PACKETS[:2000]
    stats = decoder.stats
    assert stats.crc_failures > 500 and stats.dropped_bytes > 0
    assert_accounts_balance(decoder, 12)


def test_a_stray_header_just_before_a_packet_does_not_swallow_it():
    for stray in (b"\xbb", b"\xbb\xbb", b"\x00\xbb", b"\xbb\x01\xbb"):
        assert Decoder(Telemetry).feed(stray + PACKETS[0].to_bytes()) == [PACKETS[0]]


def test_garbage_with_stray_headers_between_commands():
    # Commands have no CRC: a 0xAA followed by 0..9 is a command, so here strays are followed by 10..169.
    rng = random.Random(8)
    data = b"".join(garbage(rng, 0xAA, range(10, 0xAA)) + c.to_bytes() for c in COMMANDS)
    decoder = Decoder(Command)
    assert feed_in_chunks(decoder, data, [1, 5, 64]) == COMMANDS
    assert decoder.stats.unknown_actions > 100
    assert_accounts_balance(decoder, 6)


def test_unknown_actions_are_dropped_and_counted():
    unknown_10, unknown_255 = b"\xaa\x0a\x01\x00\x00\x00", b"\xaa\xff\x00\x00\x00\x00"
    data = unknown_10 + COMMANDS[0].to_bytes() + unknown_255 + COMMANDS[1].to_bytes()
    decoder = Decoder(Command)
    assert decoder.feed(data) == COMMANDS[:2]
    assert decoder.stats.unknown_actions == 2 and decoder.stats.dropped_bytes == 12


def test_flipped_bits_are_rejected_and_the_rest_recovered():
    rng = random.Random(9)
    damaged_indices = set(rng.sample(range(1000), 100))
    parts = []
    for index, packet in enumerate(PACKETS[:1000]):
        data = bytearray(packet.to_bytes())
        if index in damaged_indices:
            bit = rng.randrange(8, 96)  # any bit but the header's
            data[bit // 8] ^= 1 << (bit % 8)
        parts.append(bytes(data))
    decoder = Decoder(Telemetry)
    got = decoder.feed(b"".join(parts))
    assert got == [p for i, p in enumerate(PACKETS[:1000]) if i not in damaged_indices]
    assert decoder.stats.crc_failures >= 100


def test_good_crc_with_a_field_out_of_range_is_dropped_and_counted():
    body = bytearray(PACKETS[0].to_bytes()[:11])
    body[7] = 2  # button
    decoder = Decoder(Telemetry)
    assert decoder.feed(bytes(body) + bytes((crc8(body),)) + PACKETS[1].to_bytes()) == [PACKETS[1]]
    assert decoder.stats.invalid_fields == 1


@SETTINGS
@given(st.binary(max_size=3000), st.lists(st.integers(1, 700), min_size=1, max_size=8))
def test_never_raises_and_follows_the_rule_on_any_bytes(data, sizes):
    for kind in (Telemetry, Command):
        decoder = Decoder(kind)
        assert feed_in_chunks(decoder, data, sizes) == reference_decode(data, kind)
        assert_accounts_balance(decoder, kind.SIZE, 7 if kind is Command else None)


@SETTINGS
@given(st.lists(st.one_of(st.binary(max_size=20), st.sampled_from([p.to_bytes() for p in PACKETS[:50]]),
                          st.sampled_from([c.to_bytes(Form.CHECKED) for c in COMMANDS[:30]]),
                          st.sampled_from([c.to_bytes() for c in COMMANDS[:30]]),
                          st.sampled_from([checked_twin(p).to_bytes() for p in PACKETS[:30]]),
                          st.just(b"\xbb"), st.just(b"\xaa"), st.just(b"\xac"), st.just(b"\xbc")),
                 max_size=60),
       st.lists(st.integers(1, 40), min_size=1, max_size=5))
def test_packets_mixed_with_junk_follow_the_rule(pieces, sizes):
    data = b"".join(pieces)
    for kind in (Telemetry, Command):
        assert feed_in_chunks(Decoder(kind), data, sizes) == reference_decode(data, kind)


def test_located_packets_carry_their_stream_offsets():
    decoder = Decoder(Telemetry)
    data = b"\x00" * 5 + STREAM[:36]
    located = decoder.feed_located(data[:10]) + decoder.feed_located(data[10:])
    assert located == [(5, PACKETS[0]), (17, PACKETS[1]), (29, PACKETS[2])]


def test_bytes_like_chunks_are_accepted():
    decoder = Decoder(Telemetry)
    assert decoder.feed(bytearray(STREAM[:12])) + decoder.feed(memoryview(STREAM[12:24])) == PACKETS[:2]


def test_a_decoder_is_for_packets_only():
    with pytest.raises(TypeError, match="Telemetry or Command"):
        Decoder(int)
