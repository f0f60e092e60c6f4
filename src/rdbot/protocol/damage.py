"""Damaged packets on demand: what a decoder lets through of packets hit by bit flips (tests, bench).

`damage(packets, size, rate, count, rng)` draws `count` packets from `packets` (each `size`
bytes), every one hit by at least one flip: a packet of n bits takes k flips with the
probability a line with bit error rate `rate` gives it (Binomial(n, rate) given k >= 1), at k
distinct places. `accepted(...)` decodes the damaged stream as a receiver would and counts,
by form, the commands that came out different from what was sent: a checked command read where a
damaged packet began (what its CRC-8 must catch), one read from the bytes inside a damaged packet
while the decoder resynchronises (a false frame: its CRC passes 1 time in 256), and seed commands.
A stream of damaged checked packets is read as the base reads it, by a base that has heard the
brain's good ones (a valid 0xAC first), so its latch refuses every 0xAA (counted: `seed_refused`).
A stream of seed packets is read without the latch, to measure the seed form itself; the false
0xAC frames found in it (`checked_inside`) are how often such damage would close the latch of a
base talking to a `wire = "seed"` brain (after which it refuses that brain's commands, and its
watchdog holds it stopped until it restarts).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rdbot.protocol.decoder import Decoder
from rdbot.protocol.packets import (
    CHECKED_COMMAND_HEADER,
    CHECKED_COMMAND_SIZE,
    COMMAND_HEADER,
    Action,
    Command,
    Form,
)


@dataclass(frozen=True, slots=True)
class Damaged:
    """A stream of `count` back-to-back damaged packets of `size` bytes, what each was, its flip count."""

    stream: bytes
    size: int
    originals: np.ndarray  # index into the packets given, per damaged packet
    flips: np.ndarray  # bits flipped, per damaged packet


def damage(packets: Sequence[bytes], size: int, rate: float, count: int, rng: np.random.Generator) -> Damaged:
    """`count` packets drawn from `packets`, each with >= 1 bit flipped at the line's bit error `rate`."""
    if not 0.0 < rate < 1.0:
        raise ValueError(f"rate must be a bit error rate in (0, 1), got {rate!r}")
    bits = size * 8
    flips = rng.binomial(bits, rate, count)
    while not flips.all():  # condition on at least one flip: redraw the packets that got none
        zero = flips == 0
        flips[zero] = rng.binomial(bits, rate, int(zero.sum()))
    masks = np.zeros(count, dtype=np.uint64)
    single = flips == 1
    masks[single] = np.left_shift(np.uint64(1), rng.integers(0, bits, int(single.sum())).astype(np.uint64))
    for index in np.flatnonzero(~single):
        places = rng.choice(bits, int(flips[index]), replace=False)
        masks[index] = np.bitwise_or.reduce(np.left_shift(np.uint64(1), places.astype(np.uint64)))
    originals = rng.integers(0, len(packets), count)
    words = np.array([int.from_bytes(p, "little") for p in packets], dtype=np.uint64)[originals] ^ masks
    stream = words.view(np.uint8).reshape(count, 8)[:, :size].tobytes()
    return Damaged(stream, size, originals, flips)


@dataclass(frozen=True, slots=True)
class Accepted:
    """Commands a decoder returned from a damaged stream that differ from the packet sent there."""

    checked: int  # read as checked commands where a damaged packet began
    checked_inside: int  # false checked frames: a 0xAC inside a damaged packet, and a CRC that passed
    seed: int  # read as seed commands (0xAA anywhere: a flipped header, or bytes inside a packet)
    seed_refused: int  # valid seed commands the latched base refused (the decoder's `seed_refused`)


def accepted(damaged: Damaged, sent: Sequence[Command]) -> Accepted:
    """Decode `damaged` as the base does and count the corrupted commands it accepts, by form."""
    checked = inside_frames = seed = 0
    stream, size = damaged.stream, damaged.size
    checked_form = size == CHECKED_COMMAND_SIZE
    decoder = Decoder(Command, latch=checked_form)
    heard = Command(Action.HEARTBEAT).to_bytes(Form.CHECKED) if checked_form else b""
    decoder.feed(heard)  # the brain's good checked packets came first: the latch is closed
    for offset, command in decoder.feed_located(stream):
        offset -= len(heard)
        index, inside = divmod(offset, size)
        original = sent[int(damaged.originals[index])]
        if inside == 0 and command == original:
            continue  # the flips fell where they changed nothing the command carries
        if stream[offset] == CHECKED_COMMAND_HEADER:
            checked += inside == 0
            inside_frames += inside != 0
        elif stream[offset] == COMMAND_HEADER:
            seed += 1
    return Accepted(checked, inside_frames, seed, decoder.stats.seed_refused)
