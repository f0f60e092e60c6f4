"""The flashed firmware as the base: `base.elf` running in simavr (firmware/sim's `rdsim`), behind
the same `tick` as the Python `BaseController`.

    base = SimavrBase("firmware/base/build/base.elf")
    outputs = base.tick(now, received, readings)   # sensors in, bytes in; simulated time to `now`
    base.close()

Each tick sets the board's sensors from `readings` (rangers, gyro Z, payload button, the battery's
voltage at A1), hands `received` to UART0, and runs the AVR up to `now` on its own clock (16 MHz:
the cycle count is the base's time); the outputs are what the firmware drives at that moment:
the bytes it sent, the motor shield's PWM/direction/brake, the servo angle from OC1B's pulse width,
and the LCD's two lines decoded from the PCF8574's writes. `Harness` is the process and its line
protocol (docs/hardware.md, "The simavr harness"), for tests and benchmarks that drive it directly.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from rdbot.base.hal import LCD_WIDTH, Outputs, Readings, WheelDrive
from rdbot.protocol import Command, Decoder, DecoderStats

F_CPU = 16_000_000
SIM_DIR = Path(__file__).resolve().parents[3] / "firmware" / "sim"
_UART_CHUNK = 512  # bytes per `uart` command (the harness's limit)
SERVO_MIN_US, SERVO_MAX_US = 500.0, 2500.0  # MG90S: 0 deg .. 180 deg, linear (BOARD.md)


class FirmwareError(RuntimeError):
    """The harness could not start or stopped answering; the message is one line saying why."""


def harness_binary() -> Path:
    """The `rdsim` binary: $RDBOT_RDSIM, or firmware/sim/build/rdsim, built with make if missing."""
    if "RDBOT_RDSIM" in os.environ:
        return Path(os.environ["RDBOT_RDSIM"])
    binary = SIM_DIR / "build" / "rdsim"
    if not binary.exists():
        if shutil.which("make") is None or not (SIM_DIR / "Makefile").exists():
            raise FirmwareError(f"no simavr harness at {binary}: build it with `make -C {SIM_DIR}`")
        done = subprocess.run(["make", "-s", "-C", str(SIM_DIR)], capture_output=True, text=True)
        if done.returncode != 0:
            why = (done.stderr.strip().splitlines() or ["make failed"])[-1]
            raise FirmwareError(f"cannot build the simavr harness ({why}): install simavr, "
                                "libsimavr-dev and libelf-dev, then `make -C firmware/sim`")
    return binary


def parse_report(line: str) -> dict[str, str]:
    """The `key=value` fields of one "ok ..." report line."""
    return dict(field.split("=", 1) for field in line.split()[1:] if "=" in field)


class Harness:
    """One `rdsim` process: an ATmega328P running `elf`, spoken to over its stdin/stdout."""

    def __init__(self, elf: str | Path, *, pty: bool = False, imu: bool = True) -> None:
        argv = [str(harness_binary()), *(["--pty"] if pty else []), *([] if imu else ["--no-imu"]), str(elf)]
        # simavr's own errors go to a file, never a pipe that could fill and block it; kept while it runs
        self.log = tempfile.TemporaryFile(mode="w+")  # noqa: SIM115
        self._proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      stderr=self.log, text=True, bufsize=1)
        ready = self._proc.stdout.readline() if self._proc.stdout else ""
        if not ready.startswith("ready"):
            self._proc.wait()
            self.log.seek(0)
            err = self.log.read().strip()
            self.log.close()
            raise FirmwareError(err.splitlines()[-1] if err else f"the harness did not start: {ready!r}")
        fields = dict(f.split("=", 1) for f in ready.split()[1:])
        self.pty: str | None = fields.get("pty")

    def exchange(self, commands: list[str]) -> list[str]:
        """Send `commands` in one write and return their replies, in order; raises on an "err"."""
        proc = self._proc
        assert proc.stdin is not None and proc.stdout is not None
        try:
            proc.stdin.write("".join(c + "\n" for c in commands))
            proc.stdin.flush()
            replies = [proc.stdout.readline() for _ in commands]
        except (BrokenPipeError, OSError):
            replies = [""]
        if any(not r for r in replies):
            code = proc.poll()
            raise FirmwareError(f"the simavr harness stopped (exit status {code})")
        bad = [r.strip() for r in replies if not r.startswith("ok")]
        if bad:
            raise FirmwareError(f"the harness refused a command: {bad[0]}")
        return [r.rstrip("\n") for r in replies]

    def run(self, cycles: int) -> dict[str, str]:
        """Advance simulated time by `cycles` and return the report."""
        return parse_report(self.exchange([f"run {cycles}"])[0])

    def close(self) -> None:
        """Stop the process."""
        proc = self._proc
        if proc.poll() is None:
            try:
                assert proc.stdin is not None
                proc.stdin.write("quit\n")
                proc.stdin.flush()
                proc.wait(timeout=2)
            except (BrokenPipeError, OSError, subprocess.TimeoutExpired):
                proc.kill()
                proc.wait()
        for stream in (proc.stdin, proc.stdout):
            if stream is not None:
                stream.close()
        self.log.close()


@dataclass(frozen=True, slots=True)
class BatteryDivider:
    """The divider on A1 and the pack's empty and full voltages: they must match firmware/base's header."""

    ratio: float = 3.0     # pack volts per pin volt (e.g. 20 kΩ over 10 kΩ)
    empty_v: float = 6.6   # 2S Li-ion: 3.3 V a cell
    full_v: float = 8.4    # 4.2 V a cell

    def pin_mv(self, percent: int | None) -> int:
        """The pin's voltage in mV for a charge in percent; 0 (no divider fitted) for None."""
        if percent is None:
            return 0
        volts = self.empty_v + (self.full_v - self.empty_v) * percent / 100.0
        return max(0, min(5000, round(volts / self.ratio * 1000)))


def servo_degrees(pulse_us: float) -> int | None:
    """The MG90S's angle for a pulse width, or None without a pulse."""
    if pulse_us <= 0:
        return None
    fraction = (min(max(pulse_us, SERVO_MIN_US), SERVO_MAX_US) - SERVO_MIN_US) / (SERVO_MAX_US - SERVO_MIN_US)
    return round(180 * fraction)


def lcd_text(hex_line: str) -> str:
    """An LCD line from the harness's hex, the HD44780's ASCII range as is, anything else as '?'."""
    return "".join(chr(b) if 0x20 <= b < 0x7F else "?" for b in bytes.fromhex(hex_line))[:LCD_WIDTH]


class SimavrBase:
    """A `Controller` whose logic is the compiled firmware in simavr (see the module docstring)."""

    def __init__(self, elf: str | Path, *, divider: BatteryDivider | None = None, imu: bool = True) -> None:
        self._harness = Harness(elf, imu=imu)
        self._divider = divider or BatteryDivider()
        self._t0: float | None = None
        self._cycles = 0  # cycles asked for so far: the base's clock
        self._sent: dict[str, str] = {}
        self._servo_deg = 0  # before any pulse the hatch is where it was left: closed
        self._commands = Decoder(Command, latch=True)  # as the firmware reads them (its latch)
        self.report: Mapping[str, str] = {}

    @property
    def cycles(self) -> int:
        """The AVR's simulated time, in CPU cycles."""
        return self._cycles

    @property
    def protocol_stats(self) -> DecoderStats:
        """The command stream fed to the firmware, decoded here as it decodes it: packets, drops, refusals."""
        return self._commands.stats

    def tick(self, now: float, received: bytes, readings: Readings) -> Outputs:
        """Set the sensors, hand over `received`, run the AVR up to `now`; what it drives then."""
        if self._t0 is None:
            self._t0 = now
        target = round((now - self._t0) * F_CPU)
        commands = self._sensor_commands(readings)
        if received:
            self._commands.feed(received)
            chunks = range(0, len(received), _UART_CHUNK)
            commands += [f"uart {received[i:i + _UART_CHUNK].hex()}" for i in chunks]
        commands.append(f"run {max(0, target - self._cycles)}")
        self._cycles = max(target, self._cycles)
        self.report = report = parse_report(self._harness.exchange(commands)[-1])
        degrees = servo_degrees(float(report["servo_us"]))
        if degrees is not None:
            self._servo_deg = degrees
        return Outputs(
            tx=bytes.fromhex(report["tx"]),
            left=WheelDrive(int(report["lpwm"]), report["ldir"] == "1", report["lbrake"] == "1"),
            right=WheelDrive(int(report["rpwm"]), report["rdir"] == "1", report["rbrake"] == "1"),
            servo_deg=self._servo_deg,
            lcd=(lcd_text(report["lcd1"]), lcd_text(report["lcd2"])),
        )

    def _sensor_commands(self, r: Readings) -> list[str]:
        """The setter commands for the values that changed since the last tick."""
        wanted = {
            "range": f"{r.left_cm} {r.right_cm} {r.front_cm} {r.back_cm}",
            "gyro": str(r.gyro_z_raw),
            "button": "1" if r.button else "0",
            "battery": str(self._divider.pin_mv(r.battery_pct)),
        }
        changed = [f"{name} {value}" for name, value in wanted.items() if self._sent.get(name) != value]
        self._sent = wanted
        return changed

    def close(self) -> None:
        """Stop the simulator."""
        self._harness.close()
