"""A rig that drives a real BaseController on virtual time with plain sensor values."""

from __future__ import annotations

import dataclasses

import pytest

from rdbot.base import BaseConfig, BaseController, Outputs, Readings
from rdbot.base.firmware import FirmwareBase
from rdbot.protocol import Action, AnyTelemetry, CheckedTelemetry, Command, Form, Telemetry


class Rig:
    """Ticks a controller every `step_ms` milliseconds, recording outputs and decoded telemetry."""

    def __init__(self, config: BaseConfig | None = None, step_ms: int = 1, controller=None) -> None:
        self.config = config or BaseConfig()
        self.controller = controller or BaseController(self.config)
        self.step_ms = step_ms
        self.ms = 0  # virtual time of the next tick, integer milliseconds so times stay exact
        self.readings = Readings(100, 100, 200, 200, 0, True, None)
        self.pending = b""
        self.outputs: Outputs | None = None
        self.packets: list[tuple[int, AnyTelemetry]] = []  # (ms, packet), either form
        self.history: list[tuple[int, Outputs]] = []

    @property
    def now(self) -> float:
        return self.ms / 1000

    def send(self, action: Action | int, arg: int = 0, form: Form = Form.SEED) -> None:
        """Queue a command for the next tick."""
        self.pending += Command(action, arg).to_bytes(form)

    def send_raw(self, data: bytes) -> None:
        self.pending += data

    def set(self, **changes) -> None:
        """Change the sensor readings from the next tick on."""
        self.readings = dataclasses.replace(self.readings, **changes)

    def tick(self) -> Outputs:
        received, self.pending = self.pending, b""
        self.outputs = self.controller.tick(self.now, received, self.readings)
        self.history.append((self.ms, self.outputs))
        if self.outputs.tx:
            kind = CheckedTelemetry if self.outputs.tx[0] == CheckedTelemetry.HEADER else Telemetry
            self.packets.append((self.ms, kind.from_bytes(self.outputs.tx)))
        self.ms += self.step_ms
        return self.outputs

    def run(self, ms: int) -> Outputs:
        """Tick for `ms` milliseconds of virtual time."""
        end = self.ms + ms
        while self.ms < end:
            self.tick()
        return self.outputs

    def calibrate(self) -> None:
        """Tick still until the gyro calibration is done, with the brain's heartbeat flowing."""
        while not self.controller.calibrated:
            if self.ms % 1000 == 0:
                self.send(Action.HEARTBEAT)
            self.tick()

    @property
    def wheels(self) -> tuple[int, int]:
        return self.outputs.left.signed_pwm, self.outputs.right.signed_pwm


@pytest.fixture(params=["python", "firmware"])
def rig(request) -> Rig:
    """A calibrated base, stopped, in a 200 cm-wide clear corridor centre (100 cm each side): the
    Python base, then the firmware's core (its host build), so every behaviour is checked on both."""
    controller = None
    if request.param == "firmware":
        controller = FirmwareBase(request.getfixturevalue("library"))
    r = Rig(controller=controller)
    r.calibrate()
    return r


@pytest.fixture
def make_rig():
    """Build a rig with its own configuration and tick length (not yet calibrated)."""
    return Rig
