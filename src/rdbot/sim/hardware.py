"""The base's peripherals over a simulated World: one object implementing every HAL Protocol, and a fast loop.

    hardware = sim_hardware(world)
    run_once(controller, hardware, link, world.now)   # reads the world's sensors, drives its actuators
    world.step(0.005)

    step_base(controller, world, link, 0.005)         # the same in one call, without the HAL's checks
"""

from __future__ import annotations

from rdbot.base.hal import Controller, Hardware, Outputs, WheelDrive
from rdbot.protocol import Link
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


def step_base(controller: Controller, world: World, link: Link, dt: float) -> Outputs:
    """One loop of the base on the simulated robot, then `dt` seconds of the world.

    What `run_once` over `sim_hardware(world)` followed by `world.step(dt)` does, the fast way: the
    world's readings are in range by construction, so they skip the driver checks, and the actuators
    are applied by the world's step only when the controller's outputs changed.
    """
    outputs = controller.tick(world.now, link.read(), world.readings())
    if outputs.tx:
        link.write(outputs.tx)
    world.step(dt, outputs)
    return outputs
