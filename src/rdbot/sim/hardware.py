"""The base's peripherals over a simulated World: one object implementing every HAL Protocol.

    hardware = sim_hardware(world)
    run_once(controller, hardware, link, world.now)   # reads the world's sensors, drives its actuators
    world.step(0.005)
"""

from __future__ import annotations

from rdbot.base.hal import Hardware, WheelDrive
from rdbot.sim.world import World


class SimHardware:
    """Motors, ultrasonics, IMU, payload button, hatch servo, LCD and battery gauge of a `World`."""

    __slots__ = ("world",)

    def __init__(self, world: World) -> None:
        self.world = world

    def set(self, left: WheelDrive, right: WheelDrive) -> None:
        """Motors: drive both wheels as told until the next call."""
        self.world.drive(left, right)

    def read(self) -> tuple[int, int, int, int]:
        """Ultrasonics: the held left, right, front, back readings, whole cm."""
        return self.world.ranges_cm

    def gyro_z_raw(self) -> int:
        """IMU: the raw int16 gyro Z."""
        return self.world.gyro_raw

    def pressed(self) -> bool:
        """Payload button: True while the tray is on it."""
        return self.world.button

    def write(self, deg: int) -> None:
        """Hatch servo: move toward `deg`."""
        self.world.move_servo(deg)

    def show(self, line1: str, line2: str) -> None:
        """LCD: display two lines."""
        self.world.show(line1, line2)

    def percent(self) -> int:
        """Battery gauge: whole percent."""
        return self.world.battery_pct


def sim_hardware(world: World) -> Hardware:
    """The `Hardware` bundle for `run_once`, every peripheral backed by `world`."""
    sim = SimHardware(world)
    return Hardware(sim, sim, sim, sim, sim, sim, sim)
