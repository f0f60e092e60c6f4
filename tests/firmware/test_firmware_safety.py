"""The firmware core's watchdog and its bad input, in the core's own time (the host build)."""

from __future__ import annotations

import random
import struct

from rdbot.base import BaseMode, Readings
from rdbot.base.firmware import FirmwareBase
from rdbot.protocol import Action, Command, Telemetry
from rdbot.protocol.packets import crc8

STILL = Readings(80, 80, 200, 200, 0, True, None)


class Core:
    """Ticks the core every `step_us` of its own time (micros(), starting anywhere, wrapping at 2**32)."""

    def __init__(self, library, start_us: int = 0, step_us: int = 1000) -> None:
        self.base = FirmwareBase(library)
        self.us, self.step_us = start_us, step_us
        self.outputs = []

    def tick(self, received: bytes = b"", readings: Readings = STILL):
        out = self.base.tick(self.us / 1e6, received, readings)
        self.outputs.append((self.us, out))
        self.us += self.step_us
        return out

    def calibrate(self) -> None:
        while not self.base.calibrated:
            self.tick(Command(Action.HEARTBEAT).to_bytes())


def checked(action: int, arg: int) -> bytes:
    body = struct.pack("<BBi", 0xAC, action, arg)
    return body + bytes([crc8(body)])


def watchdog_stop_after_silence(library, start_us: int, packet: bytes) -> int:
    """µs from the last valid packet to the tick the wheels read 0, cruising forward meanwhile."""
    core = Core(library, start_us)
    core.calibrate()
    core.tick(packet)
    last_packet_us = core.us - core.step_us
    while core.base.wheels_pwm != (0, 0) or core.base.mode is BaseMode.FORWARD:
        out = core.tick()
        assert core.us - last_packet_us < 4_000_000, "the watchdog never fired"
        if core.base.mode is BaseMode.WATCHDOG_STOP:
            assert (out.left.pwm, out.right.pwm) == (0, 0)
            return core.us - core.step_us - last_packet_us
    raise AssertionError("the base stopped before its watchdog")


def test_the_watchdog_stops_the_motors_3_s_after_the_last_valid_packet(library):
    for start_us in (0, 2**32 - 1_000_000):  # also across micros() wrapping
        for packet in (Command(Action.FWD).to_bytes(), checked(Action.FWD, 0)):
            assert abs(watchdog_stop_after_silence(library, start_us, packet) - 3_000_000) <= 50_000


def test_garbage_and_corrupt_checked_packets_do_not_feed_the_watchdog_nor_move_the_base(library):
    core = Core(library)
    core.calibrate()
    rng = random.Random(14)
    fed_at = core.us
    core.tick(checked(Action.FWD, 0))
    for i in range(3500):  # 3.5 s of corrupt FWDs, one bit flipped in each: none is acted on
        packet = bytearray(checked(Action.FWD if i % 2 else Action.BACK, 120))
        bit = rng.randrange(8, 56)
        packet[bit // 8] ^= 1 << (bit % 8)
        core.tick(bytes(packet))
    stops = [us for us, out in core.outputs if us > fed_at and out.left.pwm == 0 and out.right.pwm == 0]
    assert core.base.mode is BaseMode.WATCHDOG_STOP and stops
    assert abs(stops[0] - fed_at - 3_000_000) <= 50_000  # past the ramp up, the first 0 is the watchdog's
    assert core.base.protocol_stats.crc_failures == 3500
    assert core.base.stats.commands == core.base.protocol_stats.packets  # no corrupt packet acted on


def test_any_byte_stream_never_raises_and_telemetry_keeps_flowing(library):
    core = Core(library, step_us=5000)
    rng = random.Random(3)
    for _ in range(4000):
        core.tick(rng.randbytes(rng.randrange(0, 80)))
    packets = [out.tx for _, out in core.outputs if out.tx]
    assert len(packets) == 4000 * 5000 // 50_000
    for packet in packets:
        Telemetry.from_bytes(packet)  # every one a valid packet


def test_a_missing_imu_shows_an_error_refuses_motion_and_still_sends_telemetry(library):
    core = Core(library)
    core.base.imu_missing()
    for _ in range(2000):
        out = core.tick(Command(Action.FWD).to_bytes())
    assert out.lcd == ("Erreur IMU".ljust(16), "Moteurs bloques ")
    assert core.base.mode is BaseMode.CALIBRATING and core.base.wheels_pwm == (0, 0)
    assert core.base.stats.refused == 2000
    assert sum(1 for _, o in core.outputs if o.tx) == 2000 // 50


def test_telemetry_answers_in_the_form_of_the_latest_valid_command_until_the_latch(library):
    core = Core(library)
    core.calibrate()
    forms = []
    heartbeat = Command(Action.HEARTBEAT).to_bytes()
    for packet in (heartbeat, checked(Action.HEARTBEAT, 0), heartbeat, checked(Action.FWD, 0)):
        core.tick(packet)
        for _ in range(50):
            out = core.tick()
            if out.tx:
                forms.append(out.tx[0])
                assert crc8(out.tx[:11]) == out.tx[11]
    assert forms == [0xBB, 0xBC, 0xBC, 0xBC]  # the seed heartbeat after a 0xAC: refused
    assert core.base.protocol_stats.seed_refused == 1


def test_the_checked_odometer_is_the_running_sum_of_the_seed_deltas(library):
    seed, checked_core = Core(library, step_us=5000), Core(library, step_us=5000)
    for core in (seed, checked_core):
        core.calibrate()
    deltas, odometer = [], []
    for i in range(6000):  # forward, back, forward: the sum goes up, down and wraps past 255
        action = (Action.FWD, Action.BACK, Action.FWD)[i // 2000]
        a = seed.tick(Command(action, 255).to_bytes() if i % 500 == 0 else b"")
        b = checked_core.tick(checked(action, 255) if i % 500 == 0 else b"")
        if a.tx:
            assert b.tx[0] == 0xBC and b.tx[1:9] == a.tx[1:9] and b.tx[10] == a.tx[10]
            deltas.append(struct.unpack("b", a.tx[9:10])[0])
            odometer.append(b.tx[9])
    running = [sum(deltas[: i + 1]) % 256 for i in range(len(deltas))]
    assert odometer[1:] == running[1:] and max(running) > 0
    assert sum(d for d in deltas if d > 0) > 256, "the odometer wrapped"
