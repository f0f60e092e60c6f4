"""The Python base and the firmware core side by side on the same inputs: where do they differ?"""

from __future__ import annotations

import copy
import ctypes
from collections.abc import Iterable
from dataclasses import dataclass

from rdbot.base import BaseController, Readings
from rdbot.base.firmware import FirmwareBase

Step = tuple[int, bytes, Readings]  # time in whole µs, the bytes received, the sensor sample


@dataclass
class Twins:
    """A Python base and a firmware core that have seen the same inputs."""

    python: BaseController
    firmware: FirmwareBase
    ticks: int = 0

    @classmethod
    def new(cls, library: ctypes.CDLL) -> Twins:
        return cls(BaseController(), FirmwareBase(library))

    def clone(self) -> Twins:
        """An independent pair in the same state (the core is plain memory, copied byte for byte)."""
        firmware = copy.copy(self.firmware)
        firmware._memory = ctypes.create_string_buffer(self.firmware._memory.raw, len(self.firmware._memory))
        firmware._sensors, firmware._out = type(firmware._sensors)(), type(firmware._out)()
        firmware._state = type(firmware._state)()
        return Twins(copy.deepcopy(self.python), firmware, self.ticks)

    def run(self, steps: Iterable[Step]) -> None:
        """Tick both through `steps`; AssertionError at the first tick whose outputs or state differ."""
        python, firmware = self.python, self.firmware
        for now_us, received, readings in steps:
            now = now_us / 1_000_000
            expected = python.tick(now, received, readings)
            got = firmware.tick(now, received, readings)
            if got != expected or firmware.wheels_pwm != python.wheels_pwm:
                raise AssertionError(
                    f"tick {self.ticks} at {now_us} us differs (received {received.hex(' ')}, {readings}):\n"
                    f"  python   {expected}\n  firmware {got}\n"
                    f"  wheels python {python.wheels_pwm} firmware {firmware.wheels_pwm}, "
                    f"modes {python.mode} / {firmware.mode}"
                )
            self.ticks += 1
        self.check_state()

    def check_state(self) -> None:
        """The modes, the counters and the decoder statistics agree."""
        python, firmware = self.python, self.firmware
        assert firmware.mode == python.mode
        assert firmware.calibrated == python.calibrated
        assert firmware.stats == python.stats
        assert firmware.protocol_stats == python.protocol_stats
        assert firmware.yaw_raw == python._yaw and firmware.gyro_sum_raw == python._sample_sum
