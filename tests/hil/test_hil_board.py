"""The harness's board models against the datasheets, exercised by a sketch of our own (boardtest).

Rangers: PING))) timing (750 us hold-off, 58 us per cm, no echo past 200 cm); MPU6050 registers
over Arduino's Wire; the PCF8574 + HD44780 4-bit protocol back to text; Timer1 OC1B's pulse;
Timer2's PWM; the pulled-up button; the ADC on AVcc; UART0 at 115200; the AVR's own clock.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import serial
from hilboard import Board

from rdbot.base.simavr import Harness


def test_uart_round_trip(board: Board) -> None:
    for value in (0x00, 0x41, 0x7F, 0xFE):
        assert board.ask(b"e" + bytes([value])) == bytes([value + 1])


@pytest.mark.parametrize("cm", [2, 10, 57, 150, 200])
def test_ranger_echo_is_58_us_per_cm(board: Board, cm: int) -> None:
    board.set(f"range {cm} 100 100 100")
    answer = board.ask(b"p\x00", ms=40).decode()
    index, width = answer.split()[1:]
    assert index == "0"
    assert abs(int(width) - 58 * cm) <= 0.02 * 58 * cm + 4  # pulseIn's own loop counting is ~1 % short


def test_ranger_past_200_cm_gives_no_echo(board: Board) -> None:
    board.set("range 100 201 100 255")
    assert board.ask(b"p\x01", ms=40).split() == [b"P", b"1", b"0"]  # pulseIn timed out
    assert board.ask(b"p\x03", ms=40).split() == [b"P", b"3", b"0"]
    assert board.report["triggers"] == "0,1,0,1"


def test_each_ranger_answers_on_its_own_pin(board: Board) -> None:
    board.set("range 10 20 30 40")
    widths = [int(board.ask(bytes([ord("p"), i]), ms=40).split()[2]) for i in range(4)]
    assert [round(w / 58) for w in widths] == [10, 20, 30, 40]


def test_gyro_z_over_wire(board: Board) -> None:
    assert board.ask(b"w") == b"W 104\r\n"  # WHO_AM_I = 0x68
    for raw in (-1234, 0, 32767, -32767):
        board.set(f"gyro {raw}")
        assert board.ask(b"g") == f"G {raw}\r\n".encode()


def test_missing_imu_does_not_answer(boardtest_elf: Path) -> None:
    b = Board(boardtest_elf, imu=False)
    try:
        assert b.ask(b"w") == b"W 255\r\n"
        assert int(b.report["twi_nacks"]) > 0
    finally:
        b.close()


def test_lcd_text_from_pcf8574_writes(board: Board) -> None:
    assert bytes.fromhex(board.report["lcd1"]) == b"boardtest       "
    assert board.report["backlight"] == "1"
    assert board.ask(b"l\x01" + b"Entrez le code  ", ms=20) == b"L\r\n"
    assert bytes.fromhex(board.report["lcd2"]) == b"Entrez le code  "
    assert bytes.fromhex(board.report["lcd1"]) == b"boardtest       "
    assert board.report["lcd_busy"] == "0"  # the sketch waits as the HD44780 datasheet asks


def test_servo_pulse_from_oc1b(board: Board) -> None:
    assert (board.report["servo_us"], board.report["servo_period_us"]) == ("500.5", "20000.0")  # OCR1B 1000
    for us in (1500, 2500, 500):
        assert board.ask(b"s" + us.to_bytes(2, "little")) == b"S\r\n"
        assert float(board.report["servo_us"]) == us + 0.5  # fast PWM: (OCR1B + 1) ticks of 0.5 us


def test_motor_shield_pwm_direction_brake(board: Board) -> None:
    board.ask(b"m\x80\xff\x05")  # left 128, right 255; left dir, left brake
    assert _motors(board.report) == ("128", "255", "1", "0", "1", "0")
    board.ask(b"m\x00\x07\x0a")
    assert _motors(board.report) == ("0", "7", "0", "1", "0", "1")


def _motors(r: dict[str, str]) -> tuple[str, ...]:
    return tuple(r[k] for k in ("lpwm", "rpwm", "ldir", "rdir", "lbrake", "rbrake"))


def test_payload_button_pulls_a0_low(board: Board) -> None:
    assert board.ask(b"b") == b"B 1\r\n"  # INPUT_PULLUP, nothing on the button
    board.set("button 1")
    assert board.ask(b"b") == b"B 0\r\n"
    board.set("button 0")
    assert board.ask(b"b") == b"B 1\r\n"


@pytest.mark.parametrize(("mv", "adc"), [(0, 0), (2500, 511), (5000, 1023)])
def test_battery_on_adc1(board: Board, mv: int, adc: int) -> None:
    board.set(f"battery {mv}")
    value = int(board.ask(b"a").split()[1])
    assert abs(value - adc) <= 1


@pytest.mark.parametrize("sleepy", [False, True])
def test_the_avr_clock_is_the_cycle_count(board: Board, sleepy: bool) -> None:
    if sleepy:
        assert board.ask(b"z") == b"Z 1\r\n"
        assert board.run_ms(10)["cpu"] in ("sleeping", "running")
    start = int(board.ask(b"t").split()[1])
    board.run_ms(2000)
    end = int(board.ask(b"t").split()[1])
    assert abs((end - start) - 2005) <= 2  # millis() from Timer0 follows the simulated clock (+ ask's 5 ms)
    if sleepy:
        assert board.harness.run(16)["cpu"] == "sleeping"


def test_bad_commands_are_refused_and_change_nothing(board: Board) -> None:
    replies = board.harness._proc  # noqa: SLF001 (the raw channel, to see the exact refusals)
    assert replies.stdin is not None and replies.stdout is not None
    for line in ("range 1 2", "range 1 2 3 999", "gyro 40000", "button 2", "battery -1", "uart 0", "run x",
                 "fly"):
        replies.stdin.write(line + "\n")
        replies.stdin.flush()
        assert replies.stdout.readline().startswith("err ")
    assert board.ask(b"e\x41") == b"B"


def test_uart_on_a_pty(boardtest_elf: Path) -> None:

    harness = Harness(boardtest_elf, pty=True)
    try:
        assert harness.pty and harness.pty.startswith("/dev/pts/")
        port = serial.Serial(harness.pty, 115200, timeout=0)
        harness.run(300 * 16000)
        assert port.read(100) == b"READY\r\n"
        port.write(b"eA")
        port.flush()
        harness.run(5 * 16000)
        assert port.read(10) == b"B"
        port.close()
    finally:
        harness.close()


@pytest.mark.parametrize(
    ("path", "says"),
    [("/nonexistent/base.elf", "No such file"), (sys.executable, "not AVR"), (__file__, "not an ELF")],
)
def test_refuses_what_is_not_an_avr_elf(rdsim: Path, path: str, says: str) -> None:
    done = subprocess.run([str(rdsim), path], capture_output=True, text=True, timeout=10)
    assert done.returncode == 2
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0]


def test_realtime_on_a_pty_as_a_brain_would_see_it(rdsim: Path, boardtest_elf: Path) -> None:
    """`rdsim --pty --realtime`: the AVR on the wall clock, a serial client talking to it, stdin closed."""
    proc = subprocess.Popen([str(rdsim), "--pty", "--realtime", str(boardtest_elf)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert proc.stdout is not None and proc.stdin is not None
        ready = proc.stdout.readline()
        path = ready.split("pty=")[1].strip()
        proc.stdin.close()  # no control channel: the firmware runs on by itself
        port = serial.Serial(path, 115200, timeout=0.5)  # its open may flush a "READY" already sent
        heard = b""
        for _ in range(40):  # bytes sent before the sketch's Serial.begin() are lost, as on an Uno
            port.write(b"eA")
            heard += port.read_until(b"B")
            if heard.endswith(b"B"):
                break
        assert heard.endswith(b"B"), heard
        port.close()
    finally:
        proc.kill()
        proc.wait()
