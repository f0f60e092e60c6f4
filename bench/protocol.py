"""Wire benchmark: encode and decode rates of rdbot.protocol next to peers measured in the same run.

Run: python bench/protocol.py [--packets N]. Prints packets/s, the multiple of the line rate
(115200 baud, 10 bits a byte, 12-byte telemetry: 960 packets/s), and each row's ratio to ours.
The 10 % garbage is spread between every pair of packets (a fifth of it stray 0xBB headers), the
hardest case for resynchronisation. Ours is measured returning packets (`feed`) and returning
columns (`feed_batch`, each column read once: `rdbot.protocol.batch`). Peers: a per-byte decoder
with a table CRC, building the packets (issue 17's peer: ours on 64 KiB chunks >= 4x it, printed
below the table) and keeping only each packet's tuple of fields (the least a per-byte decoder can
hand a consumer); a naive per-byte state-machine decoder (the usual firmware-style parser, CRC
byte by byte, validated constructor); raw struct.iter_unpack (no CRC, no objects): an upper
bound. The checked forms (0xAC commands, 0xBC telemetry) are measured beside the seed's, and a
second table shows what each command form lets through of damaged packets at two
bit error rates (every packet hit by at least one flip; see rdbot.protocol.damage), read as the
base reads them: the checked packets by a base whose latch a good 0xAC has closed, so a 0xAA inside
a damaged one is refused (the last column counts those refusals); the seed ones without the latch,
to measure the form itself (its "false 0xAC frames": damage that would close a seed base's latch).
"""

from __future__ import annotations

import argparse
import random
import struct
import time
from collections.abc import Callable

import numpy as np

import baseline
from rdbot.protocol import Action, CheckedTelemetry, Command, Decoder, Event, Form, ProtocolError, Telemetry
from rdbot.protocol.damage import accepted, damage
from rdbot.protocol.packets import CRC8_TABLE, TELEMETRY_SIZE
from rdbot.unchecked import unchecked

LINE_RATE = 115200 / 10 / 12  # telemetry packets per second the UART can carry
CHUNK = 65536


def _packets(count: int, rng: random.Random) -> list[Telemetry]:
    return [
        Telemetry(
            rng.randrange(256), rng.randrange(256), rng.randrange(256), rng.randrange(256),
            rng.randrange(-32768, 32768), rng.randrange(2), Event(rng.randrange(3)), rng.randrange(-128, 128),
            rng.choice((255, rng.randrange(101))),
        )
        for _ in range(count)
    ]


def _with_garbage(packets: list[Telemetry], share: float, rng: random.Random) -> bytes:
    """Packets with random garbage (a fifth of it stray 0xBB headers) making up `share` of the bytes."""
    garbage_bytes = int(len(packets) * 12 * share / (1 - share))
    out = bytearray()
    per_gap = garbage_bytes / len(packets)
    owed = 0.0
    for packet in packets:
        owed += per_gap
        while owed >= 1:
            out.append(0xBB if rng.random() < 0.2 else rng.randrange(256))
            owed -= 1
        out += packet.to_bytes()
    return bytes(out)


def _naive_decode(data: bytes) -> int:
    """Per byte: wait for 0xBB, collect 12 bytes, check them; on failure rescan after that header."""
    count, buf, index = 0, bytearray(), 0
    while index < len(data):
        byte = data[index]
        index += 1
        if not buf and byte != 0xBB:
            continue
        buf.append(byte)
        if len(buf) == 12:
            try:
                Telemetry.from_bytes(bytes(buf))
                count += 1
            except ProtocolError:
                index -= 11
            buf.clear()
    return count


_NEW_TELEMETRY = unchecked(Telemetry)
_EVENTS = tuple(Event)
_FIELDS = struct.Struct("<xBBBBhBBbBx")


def _table_decode(data: bytes, rows: bool = False) -> int:
    """Per byte with a table CRC: wait for 0xBB, fold each byte into the CRC as it comes, and at 12
    bytes check CRC and fields and build the packet (the unchecked constructor ours uses); on a
    failure rescan after that header. The plain fast decoder: the peer of issue 17's 4x target.
    `rows`: keep each packet as its tuple of fields instead (no value object), the cheapest thing a
    per-byte decoder can hand a consumer that reads every field: the honest peer of the batch
    (`Decoder.feed_batch`)."""
    table, new, events, unpack = CRC8_TABLE, _NEW_TELEMETRY, _EVENTS, _FIELDS.unpack_from
    packets: list[object] = []
    index, end, size = 0, len(data), TELEMETRY_SIZE
    start, crc = -1, 0
    while index < end:
        byte = data[index]
        index += 1
        if start < 0:
            if byte == 0xBB:
                start, crc = index - 1, table[byte]
            continue
        crc = table[crc ^ byte]
        if index - start == size:
            row = unpack(data, start)
            left, right, front, back, imu, button, event, delta, battery = row
            if crc == 0 and button <= 1 and event <= 2 and (battery <= 100 or battery == 255):
                packets.append(row if rows else
                               new(left, right, front, back, imu, button, events[event], delta, battery))
            else:
                index = start + 1
            start = -1
    return len(packets)


def _columns(data: bytes) -> list[list]:
    """The fields of clean telemetry, split into columns (the event as its enum), ready to build."""
    columns = [list(c) for c in zip(*_FIELDS.iter_unpack(data), strict=True)]
    columns[6] = [_EVENTS[e] for e in columns[6]]
    return columns


def _struct_upper_bound(data: bytes) -> int:
    return sum(1 for _ in struct.iter_unpack("<BBBBBhBBbBB", data[: len(data) // 12 * 12]))


def _checked(packets: list[Telemetry]) -> list[CheckedTelemetry]:
    return [CheckedTelemetry(p.left, p.right, p.front, p.back, p.imu_deg, p.button, p.event, p.delta_cm % 256,
                             p.battery) for p in packets]


def _ours(chunk: int, kind: type = Telemetry) -> Callable[[bytes], int]:
    def decode(data: bytes) -> int:
        decoder = Decoder(kind)
        count = 0
        for start in range(0, len(data), chunk):
            count += len(decoder.feed(data[start : start + chunk]))
        return count

    return decode


def _ours_batch(chunk: int) -> Callable[[bytes], int]:
    """Ours into columns (`Decoder.feed_batch`): every field of every packet as numpy arrays, read
    here once (a sum over each column) so nothing is left unread; no value objects."""
    def decode(data: bytes) -> int:
        decoder = Decoder(Telemetry)
        count = 0
        for start in range(0, len(data), chunk):
            batch = decoder.feed_batch(data[start : start + chunk])
            sum(int(batch[name].sum()) for name in batch.names)
            count += len(batch)
        return count

    return decode


def _best_rate(work: Callable[[], int], repeats: int) -> tuple[float, int]:
    best, done = float("inf"), 0
    for _ in range(repeats):
        start = time.process_time()  # CPU seconds of this process: the shared machine's load cancels out
        done = work()
        best = min(best, time.process_time() - start)
    return done / best, done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packets", type=int, default=100_000, help="telemetry packets per stream")
    parser.add_argument("--repeats", type=int, default=5, help="best of this many runs")
    parser.add_argument("--damaged", type=int, default=200_000, help="damaged command packets per rate")
    args = parser.parse_args()
    rng = random.Random(1)
    packets = _packets(args.packets, rng)
    commands = [Command(Action(i % 10), i) for i in range(args.packets)]
    clean = b"".join(p.to_bytes() for p in packets)
    checked = b"".join(p.to_bytes() for p in _checked(packets))
    seed_commands = b"".join(c.to_bytes() for c in commands)
    checked_commands = b"".join(c.to_bytes(Form.CHECKED) for c in commands)
    dirty = _with_garbage(packets, 0.10, rng)
    few = max(1, args.packets // 10)  # the naive peer is slow: give it a tenth of the stream
    clean_few = clean[: few * 12]
    dirty_few = _with_garbage(packets[:few], 0.10, random.Random(2))

    rows: list[tuple[str, float, int]] = []

    def measure(name: str, work: Callable[[], int]) -> None:
        rate, done = _best_rate(work, args.repeats)
        rows.append((name, rate, done))

    measure("encode  Telemetry.to_bytes", lambda: sum(1 for p in packets if p.to_bytes()))
    measure("encode  Command.to_bytes", lambda: sum(1 for c in commands if c.to_bytes()))
    measure("encode  Command.to_bytes(CHECKED)", lambda: sum(1 for c in commands if c.to_bytes(Form.CHECKED)))
    measure("decode  ours, clean, 64 KiB chunks", lambda: _ours(CHUNK)(clean))
    measure("decode  ours, clean 0xBC, 64 KiB chunks", lambda: _ours(CHUNK)(checked))
    measure("decode  ours, clean 0xBC, 12-byte chunks", lambda: _ours(12)(checked))
    measure("decode  ours, commands 0xAA, 64 KiB chunks", lambda: _ours(CHUNK, Command)(seed_commands))
    measure("decode  ours, commands 0xAC, 64 KiB chunks", lambda: _ours(CHUNK, Command)(checked_commands))
    measure("decode  ours, clean, 12-byte chunks", lambda: _ours(12)(clean))
    measure("decode  ours, 10 % garbage, 64 KiB chunks", lambda: _ours(CHUNK)(dirty))
    measure("decode  ours, batch, clean, 64 KiB chunks", lambda: _ours_batch(CHUNK)(clean))
    measure("decode  ours, batch, 10 % garbage, 64 KiB chunks", lambda: _ours_batch(CHUNK)(dirty))
    measure("decode  ours, 10 % garbage, 12-byte chunks", lambda: _ours(12)(dirty))
    measure("decode  peer: per byte, table CRC, clean", lambda: _table_decode(clean))
    measure("decode  peer: per byte, table CRC, 10 % garbage", lambda: _table_decode(dirty))
    measure("decode  peer: per byte, table CRC, tuples, clean", lambda: _table_decode(clean, rows=True))
    measure("decode  peer: per byte, table CRC, tuples, garbage", lambda: _table_decode(dirty, rows=True))
    measure("decode  peer: naive state machine, clean", lambda: _naive_decode(clean_few))
    measure("decode  peer: naive state machine, 10 % garbage", lambda: _naive_decode(dirty_few))
    measure("decode  peer: struct.iter_unpack, clean (bound)", lambda: _struct_upper_bound(clean))
    columns = _columns(clean)  # building the packets alone: what any decoder returning them must spend
    measure("bound: only building the packets (clean)", lambda: len(list(map(_NEW_TELEMETRY, *columns))))

    rates = {row[0]: row[1] for row in rows}
    ours = rates["decode  ours, clean, 64 KiB chunks"]
    print(f"rdbot.protocol wire benchmark: {args.packets:,} telemetry packets, best of {args.repeats}")
    print(f"line rate at 115200 baud: {LINE_RATE:,.0f} telemetry packets/s")
    print(f"{'case':<50} {'packets/s':>12} {'x line':>9} {'vs ours':>8} {'packets':>8}")
    for name, rate, done in rows:
        print(f"{name:<50} {rate:>12,.0f} {rate / LINE_RATE:>9,.0f} {rate / ours:>8.2f} {done:>8,}")
    _target(rates)
    _corruption(args.damaged)


def _target(rates: dict[str, float]) -> None:
    """Issue 17's ratio: ours on 64 KiB chunks against the per-byte table-CRC peer (target >= 4)."""
    print("\nissue 17: ours on 64 KiB chunks / the per-byte table-CRC peer, same run (target >= 4)")
    for stream, short in (("clean", "clean"), ("10 % garbage", "garbage")):
        peer = rates[f"decode  peer: per byte, table CRC, {stream}"]
        tuples = rates[f"decode  peer: per byte, table CRC, tuples, {short}"]
        batch = rates[f"decode  ours, batch, {stream}, 64 KiB chunks"]
        packets = rates[f"decode  ours, {stream}, 64 KiB chunks"]
        print(f"{stream:<13} batch / peer {batch / peer:5.2f}   batch / peer into tuples"
              f" {batch / tuples:5.2f}   packets (feed) / peer {packets / peer:5.2f}")


def _corruption(count: int) -> None:
    """Seed and checked commands side by side: corrupted commands the base accepts of `count` damaged."""
    rng = random.Random(3)
    sent = [Command(Action(rng.randrange(10)), rng.choice((0, rng.randrange(256), rng.randrange(10**6))))
            for _ in range(2000)]
    print(f"\ncorrupted commands accepted of {count:,} damaged packets (each with >= 1 bit flipped)")
    print(f"{'bit error rate':<16} {'seed 0xAA':>12} {'false 0xAC in 0xAA':>19} {'checked 0xAC':>14}"
          f" {'false 0xAC frames':>18} {'0xAA read in 0xAC':>18} {'0xAA refused':>13}")
    for rate in (1e-3, 1e-2):
        seed = accepted(damage([c.to_bytes() for c in sent], 6, rate, count, np.random.default_rng(1)), sent)
        checked = accepted(damage([c.to_bytes(Form.CHECKED) for c in sent], 7, rate, count,
                                  np.random.default_rng(1)), sent)
        print(f"{rate:<16g} {seed.seed:>12,} {seed.checked_inside:>19,} {checked.checked:>14,}"
              f" {checked.checked_inside:>18,}"
              f" {checked.seed:>18,} {checked.seed_refused:>13,}")


if __name__ == "__main__":
    baseline.main_or_compare(main)
