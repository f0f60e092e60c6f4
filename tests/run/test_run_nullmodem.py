"""The null-modem behaves like a crossed serial cable between two programs' serial ports."""

import os
import select
import signal
import subprocess
import sys
import threading

import pytest
import serial

from rdbot.protocol import Command, Decoder, SerialLink, Telemetry
from rdbot.protocol.packets import Action
from rdbot.run.nullmodem import NullModem

EVERY_BYTE = bytes(range(256))


def _read_exactly(port: serial.Serial, size: int) -> bytes:
    data = b""
    while len(data) < size:
        chunk = port.read(size - len(data))
        assert chunk, f"only {len(data)} of {size} bytes arrived"
        data += chunk
    return data


def test_all_256_byte_values_cross_both_ways():
    with NullModem() as cable:
        a_path, b_path = cable.paths
        with serial.Serial(a_path, 115200, timeout=5) as a, serial.Serial(b_path, 115200, timeout=5) as b:
            a.write(EVERY_BYTE * 4)
            b.write(EVERY_BYTE[::-1] * 4)
            assert _read_exactly(b, 1024) == EVERY_BYTE * 4
            assert _read_exactly(a, 1024) == EVERY_BYTE[::-1] * 4


def test_protocol_packets_cross_through_serial_links():
    with NullModem() as cable, SerialLink.open(cable.paths[0]) as brain:
        base = SerialLink.open(cable.paths[1])
        brain.write(Command(Action.UNLOCK, 123456).to_bytes())
        packet = Telemetry(200, 35, 14, 200, -90, 1, 1, -3, 77)
        base.write(packet.to_bytes())
        commands, telemetry = Decoder(Command), Decoder(Telemetry)
        got_command, got_telemetry = [], []
        for _ in range(500):
            select.select([brain.fileno(), base.fileno()], [], [], 0.01)
            got_command += commands.feed(base.read())
            got_telemetry += telemetry.feed(brain.read())
            if got_command and got_telemetry:
                break
        base.close()
        assert got_command == [Command(Action.UNLOCK, 123456)]
        assert got_telemetry == [packet]


def test_a_megabyte_arrives_whole_and_in_order():
    payload = os.urandom(1 << 20)
    with NullModem() as cable:
        with serial.Serial(cable.paths[0], timeout=5) as a, serial.Serial(cable.paths[1], timeout=5) as b:
            writer = threading.Thread(target=a.write, args=(payload,))
            writer.start()
            assert _read_exactly(b, len(payload)) == payload
            writer.join()
        assert cable.dropped == 0


def test_bytes_a_stalled_reader_never_takes_are_dropped_and_the_writer_goes_on():
    with NullModem(stall_s=0.1) as cable:
        with serial.Serial(cable.paths[0], timeout=5) as a, serial.Serial(cable.paths[1], timeout=0.5) as b:
            a.write(b"\x55" * 400_000)  # b reads nothing yet: its queue and the backlog fill up
            received = b""
            while chunk := b.read(65536):
                received += chunk
        assert cable.dropped > 0
        assert len(received) + cable.dropped == 400_000


def test_a_pulled_line_loses_both_ways_noise_arrives_and_the_taps_see_it_all():
    seen = []
    with NullModem(sent=lambda end, data: seen.append(("sent", end, data)),
                   delivered=lambda end, data: seen.append(("delivered", end, data))) as cable:
        with serial.Serial(cable.paths[0], timeout=5) as a, serial.Serial(cable.paths[1], timeout=0.3) as b:
            a.write(b"before")
            assert _read_exactly(b, 6) == b"before"
            cable.cut = True
            a.write(b"lost")
            b.write(b"gone")
            cable.inject(1, b"noise")  # not while cut either
            assert b.read(100) == b""
            a.timeout = 0.3
            assert a.read(100) == b""
            cable.cut = False
            cable.inject(1, EVERY_BYTE)
            assert _read_exactly(b, 256) == EVERY_BYTE
            a.write(b"after")
            assert _read_exactly(b, 5) == b"after"
        assert cable.cut_bytes == 8
    assert ("sent", 0, b"lost") in seen and ("sent", 1, b"gone") in seen
    delivered = b"".join(data for what, end, data in seen if what == "delivered" and end == 1)
    assert delivered == b"before" + EVERY_BYTE + b"after"
    assert seen.index(("sent", 0, b"before")) < seen.index(("delivered", 1, b"before"))


def test_links_name_the_ends_and_vanish_on_close(tmp_path):
    links = (tmp_path / "ttyV0", tmp_path / "ttyV1")
    with NullModem(links) as cable:
        assert cable.paths == (str(links[0]), str(links[1]))
        assert all(p.is_symlink() for p in links)
        with serial.Serial(cable.paths[0], timeout=5) as a, serial.Serial(cable.paths[1], timeout=5) as b:
            a.write(b"hello")
            assert _read_exactly(b, 5) == b"hello"
    assert not any(p.exists() or p.is_symlink() for p in links)


def test_a_link_path_that_is_a_real_file_is_refused(tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("not a tty")
    with pytest.raises(FileExistsError, match="not a symlink"):
        NullModem((taken, tmp_path / "free"))
    assert taken.read_text() == "not a tty"


def test_the_command_prints_both_paths_relays_and_stops_on_sigterm(tmp_path):
    links = [str(tmp_path / "a"), str(tmp_path / "b")]
    proc = subprocess.Popen([sys.executable, "-m", "rdbot", "null-modem", "--link", *links],
                            stdout=subprocess.PIPE, text=True)
    try:
        first = proc.stdout.readline()
        assert first.strip() == f"null-modem: {links[0]} <-> {links[1]}"
        with serial.Serial(links[1], timeout=5) as b, serial.Serial(links[0], timeout=5) as a:
            b.write(EVERY_BYTE)
            assert _read_exactly(a, 256) == EVERY_BYTE
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    assert not any(os.path.lexists(p) for p in links)
