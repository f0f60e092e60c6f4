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
    # The base takes the seed form too (WIRE-CHECKED): a 0xAA inside a damaged packet followed by a
    # byte 0..9 (an argument's high bytes are mostly 0) reads as a seed command - docs/wire.md.
    assert got.seed < 5_000


def test_at_one_flip_in_a_hundred_bits_no_more_pass_than_the_crc_lets_through():
    damaged = damage(CHECKED, 7, 1e-2, 1_000_000, np.random.default_rng(2))
    got = accepted(damaged, SENT)
    heavy = int((damaged.flips >= 4).sum())  # CRC-8 (0x07) catches every 1-3 bit error in 7 bytes
    assert 4000 < heavy < 7000  # about 0.56 % of the damaged packets at this rate
    # Of the heavier ones about 1 in 256 passes; allow what a binomial gives once in 10^6 draws.
    assert got.checked <= binom.ppf(1 - 1e-6, heavy, 1 / 256)
    assert got.checked_inside <= 60  # about 2 % x 10/256 x 1/256 x 10^6, as above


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
