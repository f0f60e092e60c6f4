"""What the base reports: the events waiting to be sent, the distance not yet reported, and the 20 Hz
telemetry packet (firmware/base/core/base.cpp's report, step for step).

    report = Report(event_repeats=3, odometry_cm=unit, yaw_degree=deg, sensor_max_cm=200)
    report.event(Event.OBSTACLE)              # carried by the next `event_repeats` packets
    report.odometry += wheel_speeds * dt_us   # the controller integrates; whole cm are reported
    report.checked = True                     # answer in the checked form (0xBC) from now on
    tx = report.packet(readings, front, back, yaw)

At most EVENT_QUEUE events wait (the firmware's static memory); a ninth drops the oldest. A
packet carries the whole cm driven since the last one (toward zero, at most ±127: the remainder
waits), or in the checked form the running odometer modulo 256.
"""

from __future__ import annotations

from collections import deque

from rdbot.base.hal import Readings
from rdbot.protocol import BATTERY_UNKNOWN, ODOMETER_MODULUS, Event
from rdbot.protocol.packets import telemetry_bytes

EVENT_QUEUE = 8


def _int16(value: int) -> int:
    return ((value + 32768) & 0xFFFF) - 32768


class Report:
    """The base's side of the telemetry: events queued, odometry (Fixed.odometry_cm units) to report."""

    __slots__ = ("odometry", "checked", "_odometer", "_events", "_repeats", "_unit", "_yaw_degree",
                 "_maximum")

    def __init__(self, event_repeats: int, odometry_cm: int, yaw_degree: int, sensor_max_cm: int) -> None:
        self.odometry = 0  # estimated distance not yet reported, Fixed.odometry_cm units
        self.checked = False  # the last valid command was checked: answer in the checked form
        self._odometer = 0  # the running sum of reported cm, modulo 256 (the checked telemetry's byte 9)
        self._events: deque[list] = deque(maxlen=EVENT_QUEUE)  # [event, packets left to carry it]
        self._repeats, self._unit, self._yaw_degree = event_repeats, odometry_cm, yaw_degree
        self._maximum = sensor_max_cm

    def event(self, event: Event) -> None:
        """Queue `event` for the next packets."""
        self._events.append([event, self._repeats])

    def packet(self, readings: Readings, front: int, back: int, yaw: int) -> bytes:
        """The telemetry packet now: `front`, `back` clamped already, `yaw` in Fixed.yaw_degree units."""
        event = Event.NONE
        if self._events:
            pending = self._events[0]
            event = pending[0]
            pending[1] -= 1
            if not pending[1]:
                self._events.popleft()
        unit = self._unit
        whole = abs(self.odometry) // unit  # toward zero: the remainder waits for the next packet
        delta = max(-128, min(127, whole if self.odometry >= 0 else -whole))
        self.odometry -= delta * unit
        self._odometer = (self._odometer + delta) % ODOMETER_MODULUS
        maximum, battery = self._maximum, readings.battery_pct
        return telemetry_bytes(
            min(readings.left_cm, maximum), min(readings.right_cm, maximum), front, back,
            _int16((2 * yaw + self._yaw_degree) // (2 * self._yaw_degree)),
            int(readings.button), event, self._odometer if self.checked else delta,
            BATTERY_UNKNOWN if battery is None else battery, checked=self.checked,
        )
