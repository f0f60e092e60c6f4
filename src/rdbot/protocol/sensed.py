"""The wire's edge on the brain's side: telemetry bytes in, one SI value per packet out (`Sensed`).

Everything the base reports in its wire units (whole cm, int16 degrees, an int8 delta or a
wrapping odometer, a battery byte) is converted here, once: past this module the brain sees
metres, radians, a battery fraction and None for "unknown". Nothing after it sees cm.

`TelemetryEdge.feed(bytes)` decodes both telemetry forms (docs/wire.md) and keeps the state the
conversion needs: the last IMU reading (the heading is unwrapped across the int16 wrap), the last
odometer (a checked packet's distance is the odometer's signed step since the last good packet,
so lost packets lose no distance; the first checked packet, or the first after a seed one, only
sets it), and where the last packet ended in the stream (the bytes between two packets tell how
many were lost: a seed packet's delta then covers only itself, and `Sensed.recovered` says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rdbot.protocol.decoder import Decoder, DecoderStats
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    NO_ECHO_CM,
    TELEMETRY_SIZE,
    AnyTelemetry,
    CheckedTelemetry,
    Event,
    Form,
    Telemetry,
    odometer_step,
)

CM_PER_M = 100.0  # the one place the wire's unit becomes the brain's
NO_ECHO_M = NO_ECHO_CM / CM_PER_M  # a ranger with nothing in reach reads this far


def imu_delta_deg(previous: int, current: int) -> int:
    """The turn between two int16 IMU readings, whole degrees, across the -32768..32767 wrap."""
    return (current - previous + 32768) % 65536 - 32768


@dataclass(frozen=True, slots=True)
class Sensed:
    """One telemetry packet in SI units, with what the edge knows of the packets lost before it.

    Ranges are metres from each ranger (`NO_ECHO_M` when nothing answers); `heading` is the IMU's
    yaw in radians, clockwise, unwrapped since the edge's first packet, and `turn` its change since
    the previous packet (0 for the first); `delta` is metres driven since the previous good packet
    (forward +). `lost` is the packets that went missing just before this one (from the bytes
    between them); `recovered` is True when `delta` includes their distance (the checked form's
    odometer), False when it does not (the seed form's delta counts this packet only). `battery`
    is the charge as a fraction 0..1, None when the base does not know.
    """

    left: float
    right: float
    front: float
    back: float
    heading: float
    turn: float
    delta: float
    button: bool
    event: Event
    battery: float | None
    lost: int = 0
    recovered: bool = True
    form: Form = Form.SEED

    @property
    def ranges_cm(self) -> dict[str, int]:
        """The four distances back in the base's whole cm (for a status view that shows what it measured)."""
        return {side: round(getattr(self, side) * CM_PER_M) for side in ("left", "right", "front", "back")}

    @property
    def battery_pct(self) -> int | None:
        """The battery as the base's whole percent (what SPEC's thresholds are written in), or None."""
        return None if self.battery is None else round(self.battery * 100)


class TelemetryEdge:
    """Telemetry bytes of either form → `Sensed` values, in order (see the module docstring)."""

    __slots__ = ("_decoder", "_imu", "_heading", "_odometer", "_end")

    def __init__(self) -> None:
        self._decoder: Decoder[Telemetry] = Decoder(Telemetry)
        self._imu: int | None = None
        self._heading = 0.0
        self._odometer: int | None = None  # the last checked packet's odometer; None after a seed one
        self._end: int | None = None  # stream offset just after the last packet

    @property
    def stats(self) -> DecoderStats:
        """The decoder's counters (packets, CRC failures, dropped bytes)."""
        return self._decoder.stats

    def feed(self, chunk: bytes) -> list[Sensed]:
        """The packets this chunk completes, converted."""
        return [self._convert(offset, packet) for offset, packet in self._decoder.feed_located(chunk)]

    def _convert(self, offset: int, packet: AnyTelemetry) -> Sensed:
        lost = 0 if self._end is None else round((offset - self._end) / TELEMETRY_SIZE)
        self._end = offset + TELEMETRY_SIZE
        turn = 0.0 if self._imu is None else math.radians(imu_delta_deg(self._imu, packet.imu_deg))
        self._imu = packet.imu_deg
        self._heading += turn
        if isinstance(packet, CheckedTelemetry):
            previous, self._odometer = self._odometer, packet.odometer_cm
            moved_cm = 0 if previous is None else odometer_step(previous, packet.odometer_cm)
            recovered, form = previous is not None or not lost, Form.CHECKED
        else:
            self._odometer = None
            moved_cm, recovered, form = packet.delta_cm, not lost, Form.SEED
        battery = None if packet.battery == BATTERY_UNKNOWN else packet.battery / 100
        return Sensed(
            packet.left / CM_PER_M, packet.right / CM_PER_M, packet.front / CM_PER_M, packet.back / CM_PER_M,
            self._heading, turn, moved_cm / CM_PER_M, bool(packet.button), packet.event, battery, lost,
            recovered, form,
        )
