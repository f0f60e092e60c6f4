"""R.D's firmware (firmware/base, issue 14) in simavr: the wire (the golden vectors over the pty), the
watchdog, the LCD, the hatch, a delivery, `rdbot base --firmware` on a serial line.

These run once firmware/base is on the branch (`make -C firmware/base` must then build it);
before that they are skipped, saying so; RDBOT_BASE_ELF names an ELF built elsewhere instead.
The base's pins and devices are BOARD.md's.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time
import tty
from pathlib import Path

import pytest

from rdbot.base.hal import Readings
from rdbot.base.simavr import F_CPU, SIM_DIR, BatteryDivider, Harness, SimavrBase
from rdbot.protocol import Action, Command, Decoder, Telemetry
from rdbot.run import scenario
from rdbot.run.lockstep import SimOptions
from rdbot.sites import demo_site

BASE_DIR = SIM_DIR.parent / "base"
VECTORS = Path(__file__).resolve().parents[2] / "src" / "rdbot" / "protocol" / "golden_vectors.json"
GOLDEN = json.loads(VECTORS.read_text())
TICK_S = 0.001
IDLE = Readings(200, 200, 200, 200, 0, True, None)
SETTLE_S = 3.0  # past the gyro's bias calibration at start, heartbeats keeping the watchdog fed


@pytest.fixture(scope="module")
def base_elf(rdsim: Path) -> Path:
    if os.environ.get("RDBOT_BASE_ELF"):
        return Path(os.environ["RDBOT_BASE_ELF"])
    if not (BASE_DIR / "Makefile").exists():
        pytest.skip("firmware/base is not on this branch yet (issue 14): nothing to run in simavr")
    done = subprocess.run(["make", "-C", str(BASE_DIR)], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return BASE_DIR / "build" / "base.elf"


class Uno:
    """The firmware on 1 ms ticks: sends commands, collects its telemetry and each tick's outputs."""

    def __init__(self, elf: Path, readings: Readings = IDLE) -> None:
        self.base = SimavrBase(elf)
        self.readings = readings
        self.now = 0.0
        self.decoder = Decoder(Telemetry)
        self.packets: list[tuple[float, Telemetry, bytes]] = []
        self.outputs = self.base.tick(0.0, b"", readings)
        self._raw = b""

    def run(self, seconds: float, send: bytes = b"", heartbeat_s: float | None = None) -> None:
        end, next_beat = self.now + seconds, self.now
        while self.now < end - 1e-9:
            self.now += TICK_S
            if heartbeat_s is not None and self.now >= next_beat:
                send += Command(Action.HEARTBEAT).to_bytes()
                next_beat += heartbeat_s
            self.outputs = self.base.tick(self.now, send, self.readings)
            send = b""
            if self.outputs.tx:
                self._raw += self.outputs.tx
                for packet in self.decoder.feed(self.outputs.tx):
                    self.packets.append((self.now, packet, packet.to_bytes()))

    def close(self) -> None:
        self.base.close()


@pytest.fixture
def uno(base_elf: Path):
    u = Uno(base_elf)
    u.run(SETTLE_S, heartbeat_s=0.5)
    yield u
    u.close()


def test_telemetry_at_20_hz_with_good_crcs(base_elf: Path) -> None:
    u = Uno(base_elf, Readings(123, 45, 200, 67, 0, True, None))
    try:
        u.run(SETTLE_S, heartbeat_s=0.5)
        before = len(u.packets)
        u.run(2.0, heartbeat_s=0.5)
        assert abs((len(u.packets) - before) - 40) <= 1
        assert u.decoder.stats.crc_failures == 0 and u.decoder.stats.dropped_bytes == 0
        last = u.packets[-1][1]
        measured = (last.left, last.right, last.front, last.back)
        assert measured == (123, 45, 200, 67)  # rounded: micros()' 4 us steps shorten the echo a little
        assert last.button == 1
    finally:
        u.close()


def test_the_golden_idle_packet(uno: Uno) -> None:
    golden = next(v for v in GOLDEN["telemetry"] if v["name"].startswith("idle at the base"))
    expected = bytes.fromhex(golden["hex"])
    sent = uno.packets[-1][2]
    assert sent[:10] == expected[:10]  # header, distances, heading, button, event, distance (not the battery)


class PtyUno:
    """The firmware with UART0 on a pseudo-terminal, as `rdbot brain --serial /dev/pts/N` sees it."""

    def __init__(self, elf: Path, readings: Readings) -> None:
        self.harness = Harness(elf, pty=True)
        assert self.harness.pty is not None
        self.fd = os.open(self.harness.pty, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.fd)
        r = readings
        assert r.battery_pct is not None
        battery_mv = BatteryDivider().pin_mv(r.battery_pct + 0.5)  # mid-percent: simavr's ADC reads 1 LSB low
        self.harness.exchange([f"range {r.left_cm} {r.right_cm} {r.front_cm} {r.back_cm}",
                               f"gyro {r.gyro_z_raw}", f"button {int(r.button)}", f"battery {battery_mv}"])
        self.decoder = Decoder(Telemetry)

    def run(self, seconds: float, send: bytes = b"") -> list[bytes]:
        """Write `send` to the pty, run `seconds` of AVR time in 100 ms steps; the packets read back."""
        if send:
            os.write(self.fd, send)
        packets = []
        for _ in range(round(seconds / 0.1)):
            self.harness.run(round(0.1 * F_CPU))
            with contextlib.suppress(BlockingIOError):
                while chunk := os.read(self.fd, 4096):
                    packets += [p.to_bytes() for p in self.decoder.feed(chunk)]
        return packets

    def close(self) -> None:
        os.close(self.fd)
        self.harness.close()


def _still(vector: dict) -> bool:
    return vector["action_name"] in ("HEARTBEAT", "STOP", "OPEN_SERVO", "CLOSE_SERVO", "LCD_MSG")


def test_golden_commands_over_the_pty_give_the_golden_telemetry(base_elf: Path) -> None:
    idle = {form: next(bytes.fromhex(v["hex"]) for v in GOLDEN[form] if v["name"].startswith("idle at"))
            for form in ("telemetry", "checked_telemetry")}  # the answer to a command of each form
    motions = ("FWD", "BACK", "LEFT", "RIGHT")
    for form in ("command", "checked_command"):  # a fresh base each: after a valid 0xAC it refuses 0xAA
        uno = PtyUno(base_elf, Readings(200, 200, 200, 200, 0, True, idle["telemetry"][10]))
        try:
            for _ in range(round(SETTLE_S / 0.5)):  # the gyro's calibration, the watchdog fed
                uno.run(0.5, Command(Action.HEARTBEAT).to_bytes())
            vectors = GOLDEN[form]
            # still commands first (the odometer stays 0), then motions, each stopped; UNLOCK last (delivery)
            order = ([v for v in vectors if _still(v)] + [v for v in vectors if v["action_name"] in motions]
                     + [v for v in vectors if v["action_name"] == "UNLOCK"])
            assert len(order) == len(vectors)
            expected = idle["telemetry" if form == "command" else "checked_telemetry"]
            for vector in order:
                packets = uno.run(0.2, bytes.fromhex(vector["hex"]))
                assert len(packets) >= 3, vector["name"]  # 20 Hz
                if _still(vector):
                    assert packets[-1] == expected, vector["name"]  # in the command's form, byte for byte
                else:
                    assert packets[-1][:9] == expected[:9] and packets[-1][10] == expected[10], vector["name"]
                    stop = "aa 05 00 00 00 00" if form == "command" else "ac 05 00 00 00 00 d1"
                    uno.run(0.5, bytes.fromhex(stop))
            assert uno.decoder.stats.crc_failures == 0 and uno.decoder.stats.dropped_bytes == 0
            if form == "checked_command":  # the latch: a seed heartbeat now is refused, the form stays 0xBC
                assert uno.run(0.2, Command(Action.HEARTBEAT).to_bytes())[-1][0] == 0xBC
        finally:
            uno.close()


def test_the_watchdog_stops_the_motors_3_s_after_the_last_packet(uno: Uno) -> None:
    last_packet = uno.now + TICK_S
    uno.run(0.5, send=Command(Action.FWD, 150).to_bytes())
    assert uno.outputs.left.pwm > 0 and uno.outputs.right.pwm > 0
    while uno.outputs.left.pwm or uno.outputs.right.pwm:
        uno.run(TICK_S)
        assert uno.now - last_packet < 3.2, "the motors never stopped"
    assert abs((uno.now - last_packet) - 3.0) <= 0.05


def test_unlock_shows_entrez_le_code_and_the_servo_moves(uno: Uno) -> None:
    assert uno.base.report["servo_us"] and abs(float(uno.base.report["servo_us"]) - 500) <= 1  # locked
    uno.run(0.3, send=Command(Action.UNLOCK, 123456).to_bytes(), heartbeat_s=0.5)
    assert uno.outputs.lcd[0].rstrip() == "Entrez le code"
    uno.run(0.3, send=Command(Action.OPEN_SERVO, 0).to_bytes(), heartbeat_s=0.5)
    assert abs(float(uno.base.report["servo_us"]) - 1500) <= 1  # unlocked: 90 degrees
    assert uno.outputs.servo_deg == 90


def test_a_delivery_with_the_firmware_as_the_base(base_elf: Path, tmp_path: Path) -> None:
    sim = scenario.simulation(demo_site(), tmp_path, SimOptions(seed=3, orders=("F-030",), firmware=base_elf))
    try:
        watch = scenario.Scenario(sim)
        shown: set[str] = set()  # the firmware's LCD, line 1, over the run

        def enjoyed() -> bool:
            shown.add(sim.world.lcd[0].rstrip())
            return "Bon appetit !" in shown

        assert sim.run_for(900.0, until=enjoyed)
        assert {"Entrez le code", "Code OK!"} <= shown
        result = watch.run()
    finally:
        sim.close()
    assert result["delivered"] == 1, result["deliveries"]
    assert result["collisions"] == 0, result["collision_log"]
    assert result["final_state"] == "MISSION_IDLE"


def test_rdbot_base_runs_the_firmware_on_a_serial_line(base_elf: Path) -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    started = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "rdbot", "base", "--serial", os.ttyname(slave), "--firmware", str(base_elf),
         "--duration", "2", "--brain-url", "http://127.0.0.1:9"],
        capture_output=True, text=True, env=env, timeout=300,
    )
    took = time.monotonic() - started
    os.set_blocking(master, False)
    sent = b""
    with contextlib.suppress(BlockingIOError):
        while chunk := os.read(master, 65536):
            sent += chunk
    os.close(master)
    os.close(slave)
    assert done.returncode == 0, done.stderr
    decoder = Decoder(Telemetry)
    packets = decoder.feed(sent)
    assert len(packets) >= 30 and decoder.stats.crc_failures == 0  # 20 Hz for 2 simulated seconds
    assert took >= 2.0  # paced to the wall clock: unpaced, simavr runs the sleeping firmware far faster
