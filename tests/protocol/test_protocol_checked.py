"""The checked command form against bit flips: what reaches the base of 10^6 damaged packets."""

import math
import random

import numpy as np
from scipy.stats import binom

from rdbot.protocol import Action, Command, Decoder, Form
from rdbot.protocol.damage import accepted, damage

RNG = random.Random(12)
SENT = [Command(Action(RNG.randrange(10)), RNG.choice((0, RNG.randrange(256), RNG.randrange(10**6))))
        for _ in range(2000)]
CHECKED = [c.to_bytes(Form.CHECKED) for c in SENT]
SEED = [c.to_bytes() for c in SENT]


def test_no_corrupted_checked_command_is_accepted_at_one_flip_in_a_thousand_bits():
    damaged = damage(CHECKED, 7, 1e-3, 1_000_000, np.random.default_rng(1))
    assert damaged.flips.min() >= 1 and len(damaged.stream) == 7_000_000
    got = accepted(damaged, SENT)
    assert got.checked == 0  # CRC-8 (0x07) catches every 1-3 bit error in 7 bytes
    # Resynchronising inside a damaged packet, a 0xAC among its bytes (about 2 % of packets with these
    # arguments), a valid action after it (10 in 256) and a CRC that passes (1 in 256) make a false
    # frame: about 3 in 10^6 damaged packets.
    assert got.checked_inside <= 12
    # A 0xAA inside a damaged packet followed by a byte 0..9 (an argument's high bytes are mostly 0)
    # would read as a seed command; the base, latched by the brain's good 0xAC, refuses every one.
    assert got.seed == 0
    assert 1_000 < got.seed_refused < 5_000  # about 1 in 400 damaged packets: docs/wire.md


def test_at_one_flip_in_a_hundred_bits_no_more_pass_than_the_crc_lets_through():
    damaged = damage(CHECKED, 7, 1e-2, 1_000_000, np.random.default_rng(2))
    got = accepted(damaged, SENT)
    heavy = int((damaged.flips >= 4).sum())  # CRC-8 (0x07) catches every 1-3 bit error in 7 bytes
    assert 4000 < heavy < 7000  # about 0.56 % of the damaged packets at this rate
    # Of the heavier ones about 1 in 256 passes; allow what a binomial gives once in 10^6 draws.
    assert got.checked <= binom.ppf(1 - 1e-6, heavy, 1 / 256)
    assert got.checked_inside <= 60  # about 2 % x 10/256 x 1/256 x 10^6, as above
    assert got.seed == 0  # the latch


def test_the_seed_form_takes_most_damaged_packets_as_commands():
    damaged = damage(SEED, 6, 1e-3, 100_000, np.random.default_rng(3))
    got = accepted(damaged, SENT)
    assert got.seed > 60_000  # every flip outside the header and the action's top bits goes through


def test_a_failed_checked_command_is_dropped_counted_and_the_stream_resynchronises():
    good = Command(Action.FWD, 180).to_bytes(Form.CHECKED)
    bad = bytearray(good)
    bad[2] ^= 0x01
    stop = Command(Action.STOP).to_bytes(Form.CHECKED)
    decoder = Decoder(Command)
    assert decoder.feed(bytes(bad) + stop + Command(Action.HEARTBEAT).to_bytes()) == [
        Command(Action.STOP), Command(Action.HEARTBEAT)]
    assert decoder.stats.crc_failures == 1 and decoder.last_form is Form.SEED


def test_both_forms_interleaved_in_any_chunking():
    forms = [Form.SEED, Form.CHECKED]
    stream = b"".join(c.to_bytes(forms[i % 3 == 0]) for i, c in enumerate(SENT))
    for size in (1, 5, 7, 13, 4096):
        decoder = Decoder(Command)
        out = []
        for start in range(0, len(stream), size):
            out += decoder.feed(stream[start : start + size])
        assert out == SENT
    assert math.isclose(decoder.stats.packets, len(SENT))


def test_the_latch_refuses_seed_commands_after_the_first_valid_checked_one_in_any_chunking():
    seed, checked = Command(Action.FWD, 90).to_bytes(), Command(Action.STOP).to_bytes(Form.CHECKED)
    bad = bytearray(checked)
    bad[3] ^= 0x10
    stream = seed + bytes(bad) + seed + checked + seed + b"\xaa\x0c" + seed + checked
    for size in (1, 2, 6, 7, 13, len(stream)):
        decoder = Decoder(Command, latch=True)
        out = []
        for start in range(0, len(stream), size):
            out += decoder.feed(stream[start : start + size])
        assert out == [Command(Action.FWD, 90)] * 2 + [Command(Action.STOP)] * 2
        assert decoder.latched and decoder.last_form is Form.CHECKED
        stats = decoder.stats
        assert (stats.seed_refused, stats.crc_failures, stats.unknown_actions) == (2, 1, 1)
    unlatched = Decoder(Command)
    assert len(unlatched.feed(stream)) == 6 and not unlatched.latched


def test_a_latched_decoder_reads_a_large_buffer_as_a_live_line_does():
    stream = b"".join(c.to_bytes(Form.CHECKED if i == 700 else Form.SEED) for i, c in enumerate(SENT))
    whole, live = Decoder(Command, latch=True), Decoder(Command, latch=True)
    assert whole.feed(stream) == SENT[:701]  # 12 kB at once, past the bulk path's size
    assert [p for i in range(len(stream)) for p in live.feed(stream[i : i + 1])] == SENT[:701]
    assert whole.stats == live.stats and whole.stats.seed_refused >= len(SENT) - 701
