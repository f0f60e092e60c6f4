"""Links: the pty carries every byte value, serial errors are clear, the memory link keeps line time."""

import select
import time

import pytest

from rdbot.protocol import (
    Decoder,
    Event,
    LineStats,
    LinkError,
    LinkFaults,
    SerialLink,
    Telemetry,
    memory_pair,
    parse_faults,
    pty_pair,
)

ALL_BYTES = bytes(range(256))
BYTE_TIME = 10 / 115200


def read_exactly(link, count: int, patience_s: float = 10.0) -> bytes:
    """Poll a non-blocking link until `count` bytes came (a guard against hanging, not a timing test)."""
    data, give_up = b"", time.monotonic() + patience_s
    while len(data) < count and time.monotonic() < give_up:
        data += link.read()
        if len(data) < count:
            time.sleep(0.001)
    return data


@pytest.fixture
def pty():
    master, path = pty_pair()
    with master:
        yield master, path


def test_pty_carries_all_256_byte_values_both_ways(pty):
    master, path = pty
    with SerialLink.open(path) as port:
        master.write(ALL_BYTES * 4)
        assert read_exactly(port, 1024) == ALL_BYTES * 4
        port.write(ALL_BYTES[::-1] * 4)
        assert read_exactly(master, 1024) == ALL_BYTES[::-1] * 4


def test_links_expose_a_file_descriptor_for_event_loops(pty):
    master, path = pty
    with SerialLink.open(path) as port:
        port.write(b"\xaa")
        readable, _, _ = select.select([master.fileno()], [], [], 10.0)
        assert readable == [master.fileno()] and master.read() == b"\xaa"
        master.write(b"\xbb")
        readable, _, _ = select.select([port.fileno()], [], [], 10.0)
        assert readable == [port.fileno()] and port.read() == b"\xbb"
        assert port.name == path


def test_reads_return_empty_when_nothing_arrived(pty):
    master, path = pty
    with SerialLink.open(path) as port:
        assert port.read() == b"" and master.read() == b""


def test_telemetry_crosses_the_pty_into_a_decoder(pty):
    master, path = pty
    packets = [Telemetry(200, 200, 19, 200, i, 1, Event.OBSTACLE, -2, 77) for i in range(100)]
    with SerialLink.open(path) as port:
        port.write(b"".join(p.to_bytes() for p in packets))
        assert Decoder(Telemetry).feed(read_exactly(master, 1200)) == packets


def test_missing_port_is_named(tmp_path):
    with pytest.raises(LinkError, match=f"{tmp_path}/ttyNONE does not exist"):
        SerialLink.open(str(tmp_path / "ttyNONE"))


def test_a_regular_file_is_not_a_serial_port(tmp_path):
    path = tmp_path / "capture.bin"
    path.write_bytes(b"\xbb")
    with pytest.raises(LinkError, match="not a serial port"):
        SerialLink.open(str(path))


def test_a_character_device_that_is_no_tty_is_refused():
    with pytest.raises(LinkError, match="not a tty"):
        SerialLink.open("/dev/null")


def test_a_busy_port_is_refused(pty):
    _, path = pty
    with SerialLink.open(path), pytest.raises(LinkError, match="busy"):
        SerialLink.open(path)


def test_closed_links_refuse_use(pty):
    master, path = pty
    port = SerialLink.open(path)
    port.close()
    with pytest.raises(LinkError):
        port.read()
    master.close()
    with pytest.raises(LinkError, match="closed"):
        master.write(b"x")


class Clock:
    """A virtual clock the test moves by hand."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_a_telemetry_packet_takes_its_line_time():
    clock = Clock()
    brain, base = memory_pair(clock)
    base.write(Telemetry(1, 2, 3, 4, 5, 0, 0, 0, 255).to_bytes())
    clock.now = 0.00104  # 1.04 ms: the last byte is still on the wire
    assert len(brain.read()) == 11
    clock.now = 12 * BYTE_TIME + 1e-9
    assert len(brain.read()) == 1


def test_bytes_arrive_in_order_and_never_early():
    clock = Clock()
    a, b = memory_pair(clock, baud=9600)
    a.write(ALL_BYTES)
    received = b""
    for step in range(1, 2 * 256 + 2):
        clock.now = step * 0.5 * 10 / 9600
        received += b.read()
        assert len(received) <= int(clock.now * 960 + 1e-6)
    assert received == ALL_BYTES


def test_writes_queue_back_to_back_and_directions_are_independent():
    clock = Clock()
    a, b = memory_pair(clock)
    a.write(b"\xaa" * 6)
    a.write(b"\xbb" * 6)
    b.write(b"\xcc" * 12)
    clock.now = 6 * BYTE_TIME + 1e-9
    assert b.read() == b"\xaa" * 6
    assert a.read() == b"\xcc" * 6
    clock.now = 12 * BYTE_TIME + 1e-9
    assert b.read() == b"\xbb" * 6 and a.read() == b"\xcc" * 6


def test_an_idle_line_sends_at_once():
    clock = Clock()
    a, b = memory_pair(clock)
    clock.now = 5.0
    a.write(b"xy")
    clock.now = 5.0 + 2 * BYTE_TIME + 1e-9
    assert b.read() == b"xy"


def run_faulty(faults: LinkFaults, seed: int, count: int = 20000) -> tuple[bytes, LineStats]:
    clock = Clock()
    a, b = memory_pair(clock, faults=faults, seed=seed)
    for index in range(0, count, 100):
        clock.now = index * BYTE_TIME
        a.write(bytes((index + k) % 256 for k in range(100)))
    clock.now = 10.0
    return b.read(), a.stats


def test_faults_are_deterministic_for_a_seed():
    faults = LinkFaults(drop_rate=0.05, flip_rate=0.01, cuts=((0.5, 0.2),))
    assert run_faulty(faults, seed=3) == run_faulty(faults, seed=3)
    assert run_faulty(faults, seed=3) != run_faulty(faults, seed=4)


def test_drop_and_flip_rates_show_in_the_counters():
    received, stats = run_faulty(LinkFaults(drop_rate=0.1, flip_rate=0.01), seed=1)
    assert stats.bytes_sent == 20000
    assert 0.08 < stats.bytes_dropped / stats.bytes_sent < 0.12
    expected_flipped = 1 - 0.99**8  # a byte arrives damaged if any of its 8 bits flipped
    assert 0.8 < stats.bytes_flipped / (stats.bytes_sent - stats.bytes_dropped) / expected_flipped < 1.2
    assert len(received) == stats.bytes_sent - stats.bytes_dropped


def test_everything_sent_during_a_cut_is_lost():
    clock = Clock()
    a, b = memory_pair(clock, faults=LinkFaults(cuts=((1.0, 0.5),)))
    for t, data in ((0.9, b"before"), (1.2, b"during"), (1.6, b"after")):
        clock.now = t
        a.write(data)
    clock.now = 2.0
    assert b.read() == b"beforeafter"
    assert a.stats == LineStats(bytes_sent=17, bytes_dropped=6, bytes_flipped=0)


def test_a_decoder_survives_a_faulty_line():
    clock = Clock()
    brain, base = memory_pair(clock, faults=LinkFaults(drop_rate=0.01, flip_rate=0.002), seed=5)
    decoder = Decoder(Telemetry)
    received = []
    for tick in range(2000):  # 100 s of telemetry at 20 Hz
        clock.now = tick * 0.05
        base.write(Telemetry(200, 200, 200, 200, tick % 360, 1, 0, 9, 80).to_bytes())
        received += decoder.feed(brain.read())
    intact = 0.99**12 * 0.998**96  # no byte of the packet dropped, none of its bits flipped
    assert 0.9 < len(received) / (2000 * intact) < 1.1
    assert decoder.stats.crc_failures > 0
    assert all(p.front == 200 and p.battery == 80 for p in received)


def test_a_closed_memory_end_refuses_use():
    a, _ = memory_pair(Clock())
    a.close()
    with pytest.raises(LinkError, match="closed"):
        a.write(b"x")


def test_memory_pair_checks_its_baud():
    with pytest.raises(ValueError, match="baud"):
        memory_pair(Clock(), baud=0)


def test_parse_faults():
    assert parse_faults("") == LinkFaults() == parse_faults("none")
    assert parse_faults("drop=0.01, flip=0.001,cut=30+5,cut=60+2.5") == LinkFaults(
        drop_rate=0.01, flip_rate=0.001, cuts=((30.0, 5.0), (60.0, 2.5))
    )


@pytest.mark.parametrize(
    ("spec", "words"),
    [("drop=2", "drop must be a probability in 0..1"), ("jam=1", "bad item 'jam=1'"),
     ("cut=30", "START\\+LENGTH"), ("drop", "bad item 'drop'"), ("flip=often", "bad item"),
     ("cut=1+0", "length > 0"), ("drop=0.1,", "bad item ''"), ("flip=0.5,flip=0.1", "flip is given twice")],
)
def test_parse_faults_says_what_is_wrong(spec, words):
    with pytest.raises(ValueError, match=words):
        parse_faults(spec)


@pytest.mark.parametrize(
    "kwargs", [{"drop_rate": -0.1}, {"flip_rate": 1.5}, {"drop_rate": "0.1"}, {"cuts": ((1.0,),)},
               {"cuts": ((1.0, -2.0),)}, {"cuts": ((float("nan"), 1.0),)}],
)
def test_link_faults_check_their_values(kwargs):
    with pytest.raises(ValueError):
        LinkFaults(**kwargs)
