"""The run_once glue over a hardware bundle and a real in-memory link, and a base that survives any bytes."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from rdbot.base import BaseConfig, BaseController, Hardware, Readings, WheelDrive, run_once
from rdbot.protocol import Action, Command, Decoder, Telemetry, memory_pair


class Bench:
    """Plain stand-ins for the peripherals: sensors hold values, actuators remember the last command."""

    def __init__(self) -> None:
        self.distances = (80, 90, 200, 200)
        self.gyro = 0
        self.tray = True
        self.charge: int | None = 64
        self.drives: tuple[WheelDrive, WheelDrive] | None = None
        self.servo_deg: int | None = None
        self.lines: tuple[str, str] | None = None

    def read(self) -> tuple[int, int, int, int]:
        return self.distances

    def gyro_z_raw(self) -> int:
        return self.gyro

    def pressed(self) -> bool:
        return self.tray

    def percent(self) -> int | None:
        return self.charge

    def set(self, left: WheelDrive, right: WheelDrive) -> None:
        self.drives = (left, right)

    def write(self, deg: int) -> None:
        self.servo_deg = deg

    def show(self, line1: str, line2: str) -> None:
        self.lines = (line1, line2)


def hardware(bench: Bench) -> Hardware:
    return Hardware(motors=bench, ultrasonics=bench, imu=bench, button=bench, servo=bench, lcd=bench,
                    battery=bench)


def test_run_once_carries_commands_in_and_telemetry_out():
    clock = [0.0]
    brain, base = memory_pair(lambda: clock[0])
    bench = Bench()
    controller = BaseController(BaseConfig(calibration_samples=10))
    received: list[Telemetry] = []
    decoder = Decoder(Telemetry)
    drives = None
    for ms in range(1000):
        clock[0] = ms / 1000
        if ms == 20:
            brain.write(Command(Action.FWD, 0).to_bytes())
        if ms == 900:
            drives = bench.drives
            brain.write(Command(Action.UNLOCK, 42).to_bytes() + Command(Action.OPEN_SERVO, 0).to_bytes())
        run_once(controller, hardware(bench), base, clock[0])
        received += decoder.feed(brain.read())
    assert len(received) >= 19
    assert (received[-1].left, received[-1].right, received[-1].battery) == (80, 90, 64)
    left, right = drives
    assert left == WheelDrive(180) and 130 <= right.pwm < 180  # centring toward the right (larger) side
    assert bench.servo_deg == 90
    assert bench.lines[0].startswith("Entrez le code")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.binary(max_size=40), max_size=30))
def test_any_bytes_never_break_the_base(chunks):
    controller = BaseController(BaseConfig(calibration_samples=1))
    readings = Readings(50, 60, 100, 100, 0, True, None)
    for i, chunk in enumerate(chunks):
        out = controller.tick(i * 0.01, chunk, readings)
        assert len(out.lcd) == 2 and all(len(line) == 16 for line in out.lcd)
        assert 0 <= out.servo_deg <= 180
    assert controller.protocol_stats.bytes_in == sum(map(len, chunks))
