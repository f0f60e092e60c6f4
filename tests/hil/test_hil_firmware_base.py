"""SimavrBase: a compiled sketch in simavr behind BaseController's tick, alone and driving the World."""

from __future__ import annotations

import os
import subprocess
import sys
import tty
from pathlib import Path

import pytest

from rdbot.base.hal import Readings
from rdbot.base.simavr import BatteryDivider, FirmwareError, SimavrBase, lcd_text, servo_degrees
from rdbot.geometry import Pose
from rdbot.protocol import memory_pair
from rdbot.sim.floor import Floor
from rdbot.sim.hardware import step_base
from rdbot.sim.world import World
from rdbot.sites import demo_site

CLEAR = Readings(100, 100, 150, 120, 0, False, None)


@pytest.fixture
def base(boardtest_elf: Path):
    b = SimavrBase(boardtest_elf)
    yield b
    b.close()


def _tick_until(base: SimavrBase, now: float, end: float, readings: Readings = CLEAR, send: bytes = b"",
                step: float = 0.005) -> tuple[float, bytes]:
    tx = b""
    while now < end - 1e-9:
        out = base.tick(now, send, readings)
        send = b""
        tx += out.tx
        now += step
    return now, tx


def test_tick_maps_the_board_to_outputs(base: SimavrBase) -> None:
    now, tx = _tick_until(base, 0.0, 0.3)
    assert tx == b"READY\r\n"
    out = base.tick(now, b"m\x80\xc8\x03", CLEAR)  # left 128, right 200, both forward, no brake
    now, _ = _tick_until(base, now + 0.005, now + 0.02)
    out = base.tick(now, b"", CLEAR)
    assert (out.left.pwm, out.left.forward, out.left.brake) == (128, True, False)
    assert (out.right.pwm, out.right.forward, out.right.brake) == (200, True, False)
    assert out.servo_deg == 0  # OCR1B 1000: 500.5 us
    assert out.lcd == ("boardtest       ", " " * 16)
    now, _ = _tick_until(base, now, now + 0.01, send=b"s\xdc\x05")  # 1500 us
    assert base.tick(now, b"", CLEAR).servo_deg == 90
    assert base.cycles == round(now * 16_000_000)


def test_readings_reach_the_sensors(base: SimavrBase) -> None:
    readings = Readings(33, 44, 55, 66, -500, True, 100)
    now, _ = _tick_until(base, 0.0, 0.3, readings)
    _, tx = _tick_until(base, now, now + 0.2, readings, send=b"p\x02gba")
    lines = tx.decode().split("\r\n")
    assert lines[0].startswith("P 2 ") and round(int(lines[0].split()[2]) / 58) == 55
    assert lines[1:3] == ["G -500", "B 0"]
    adc = int(lines[3].split()[1])  # 8.4 V / 3 = 2.8 V at A1: 2800 * 1024 / 5000 = 573 (simavr: 1023 scale)
    assert lines[3].startswith("A ") and abs(adc - 2800 * 1024 // 5000) <= 1


def test_the_command_stream_is_counted(base: SimavrBase) -> None:
    _tick_until(base, 0.0, 0.02, send=b"\x00\x01\xaa\x01\x00\x00\x00\x00")
    stats = base.protocol_stats
    assert stats.packets == 1 and stats.dropped_bytes == 2


def test_conversions() -> None:
    assert [servo_degrees(us) for us in (0, 400, 500, 1500, 2500, 3000)] == [None, 0, 0, 90, 180, 180]
    assert lcd_text("48c96921" + "20" * 12) == "H?i!" + " " * 12
    divider = BatteryDivider(ratio=3.0, empty_v=6.0, full_v=8.4)
    assert [divider.pin_mv(p) for p in (None, 0, 50, 100)] == [0, 2000, 2400, 2800]  # 6.0-8.4 V over 3


def test_missing_firmware_is_one_line() -> None:
    with pytest.raises(FirmwareError, match="No such file"):
        SimavrBase("/nonexistent/base.elf")


def test_the_firmware_drives_the_world(boardtest_elf: Path) -> None:
    site = demo_site()
    home = site.markers[site.kitchen_marker].pose
    world = World(Floor(site.walls(), site.meters_per_pixel), home)
    brain, wire = memory_pair(lambda: world.now)
    base = SimavrBase(boardtest_elf)
    try:
        while world.now < 0.3:
            step_base(base, world, wire, 0.005)
        brain.write(b"m\xc8\xc8\x03")  # both wheels forward at 200 through the byte wire
        start = Pose(world.truth.x, world.truth.y, world.truth.theta)
        while world.now < 1.3:
            step_base(base, world, wire, 0.005)
    finally:
        base.close()
    assert brain.read().startswith(b"READY\r\nM\r\n")
    moved = ((world.truth.x - start.x) ** 2 + (world.truth.y - start.y) ** 2) ** 0.5
    assert moved > 0.1  # a second at PWM 200 carries the robot well beyond 10 cm


def test_rdbot_base_runs_the_firmware_on_a_serial_line(boardtest_elf: Path) -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    done = subprocess.run(
        [sys.executable, "-m", "rdbot", "base", "--serial", os.ttyname(slave),
         "--firmware", str(boardtest_elf), "--duration", "0.5", "--brain-url", "http://127.0.0.1:9"],
        capture_output=True, text=True, env=env, timeout=60,
    )
    os.set_blocking(master, False)
    sent = os.read(master, 1000)
    os.close(master)
    os.close(slave)
    assert done.returncode == 0, done.stderr
    assert "firmware" in done.stdout and sent == b"READY\r\n"


def test_rdbot_base_refuses_a_bad_firmware(tmp_path: Path) -> None:
    master, slave = os.openpty()
    hexfile = tmp_path / "base.hex"
    hexfile.write_text(":00000001FF\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    done = subprocess.run([sys.executable, "-m", "rdbot", "base", "--serial", os.ttyname(slave), "--firmware",
                           str(hexfile)], capture_output=True, text=True, env=env, timeout=60)
    os.close(master)
    os.close(slave)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "not an ELF" in done.stderr


def test_the_lock_step_runner_takes_the_firmware_as_its_base(boardtest_elf: Path, tmp_path: Path) -> None:
    from rdbot.run.lockstep import SimOptions, Simulation

    options = SimOptions(firmware=boardtest_elf, scripted=False)
    sim = Simulation(demo_site(), tmp_path / "rdbot.sqlite", options)
    try:
        assert isinstance(sim.base, SimavrBase)
        sim.run_for(1.0)
        assert sim.base.cycles == round(sim.world.now * 16_000_000) - round(0.005 * 16_000_000)
        assert sim.base.protocol_stats.packets > 0  # the brain's commands reached the UART
        assert sim.world.lcd == ("boardtest       ", " " * 16)  # the sketch's LCD, on the simulated robot
    finally:
        sim.close()
    assert sim.base._harness._proc.poll() is not None  # noqa: SLF001 (closing the run stops simavr)
