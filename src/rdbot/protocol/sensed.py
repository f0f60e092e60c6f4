"""The wire's edge on the brain's side: telemetry bytes in, one SI value per packet out (`Sensed`).

Everything the base reports in its wire units (whole cm, int16 degrees, an int8 delta or a
wrapping odometer, a battery byte) is converted here, once: past this module the brain sees
metres, radians, a battery fraction and None for "unknown". Nothing after it sees cm.

`TelemetryEdge.feed(bytes)` decodes both telemetry forms (docs/wire.md) and keeps the state the
conversion needs: the last IMU reading (the heading is unwrapped across the int16 wrap), the last
odometer (a checked packet's distance is the odometer's signed step since the last good packet,
so lost packets lose no distance; the first checked packet, or the first after a seed one, only
sets it), and where and when the last packet came (the bytes between two packets, or the time,
tell how many were lost: a seed packet's delta then covers only itself, and `Sensed.recovered`
says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rdbot.protocol.decoder import Decoder, DecoderStats
from rdbot.protocol.packets import (
    BATTERY_UNKNOWN,
    NO_ECHO_CM,
    ODOMETER_MODULUS,
    TELEMETRY_SIZE,
    AnyTelemetry,
    CheckedTelemetry,
    Event,
    Form,
    Telemetry,
    odometer_step,
)
from rdbot.unchecked import unchecked

CM_PER_M = 100.0  # the one place the wire's unit becomes the brain's
NO_ECHO_M = NO_ECHO_CM / CM_PER_M  # a ranger with nothing in reach reads this far
TELEMETRY_PERIOD_S = 0.05  # the base sends a packet this often (SPEC §1: 20 Hz)
MAX_CM_PER_PACKET = 5  # top speed (0.45 m/s at PWM 255) is 2.3 cm a packet: twice that, and the carry
MAX_TURN_DEG_PER_PACKET = 20  # a pivot turns about 6 degrees a packet
RESYNC_AFTER = 3  # implausible packets in a row before the next is taken as a new reference
YAW_SPAN = math.radians(65536)  # the int16 IMU reading wraps after this many radians (not a whole turn)
ODOMETER_SPAN_M = ODOMETER_MODULUS / CM_PER_M  # the checked odometer wraps after this many metres


def imu_delta_deg(previous: int, current: int) -> int:
    """The turn between two int16 IMU readings, whole degrees, across the -32768..32767 wrap."""
    return (current - previous + 32768) % 65536 - 32768


def yaw_step(previous: float, current: float) -> float:
    """The turn between two `Sensed.yaw` readings (radians, any distance apart), wrapped to ±π.

    The int16 wrap (65536 degrees, not a whole number of turns) is undone first, then whole turns.
    """
    return math.remainder(math.remainder(current - previous, YAW_SPAN), math.tau)


def odometer_step_m(previous: float, current: float) -> float:
    """The signed metres between two `Sensed.odometer` readings, within ±1.28 m (the wire's mod 256 cm)."""
    return math.remainder(current - previous, ODOMETER_SPAN_M)


@dataclass(frozen=True, slots=True)
class Sensed:
    """One telemetry packet in SI units, with what the edge knows of the packets lost before it.

    Ranges are metres from each ranger (`NO_ECHO_M` when nothing answers); `heading` is the IMU's
    yaw in radians, clockwise, unwrapped since the edge's first packet, and `turn` its change since
    the previous packet (0 for the first); `delta` is metres driven since the previous good packet
    (forward +). `lost` is the packets that went missing just before this one (from the bytes
    between them); `recovered` is True when `delta` includes their distance (the checked form's
    odometer), False when it does not (the seed form's delta counts this packet only). `battery`
    is the charge as a fraction 0..1, None when the base does not know. `yaw` is the base's own IMU
    reading as it sent it (radians, int16 whole degrees: since the base started, not unwrapped) and
    `odometer` its wrapping odometer (metres modulo `ODOMETER_SPAN_M`; None in the seed form): the
    base's counters, which a restarted brain compares with those saved with its pose (`yaw_step`,
    `odometer_step_m`) to learn what the base did unseen.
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
    yaw: float = 0.0
    odometer: float | None = None

    @property
    def ranges_cm(self) -> dict[str, int]:
        """The four distances back in the base's whole cm (for a status view that shows what it measured)."""
        return {side: round(getattr(self, side) * CM_PER_M) for side in ("left", "right", "front", "back")}

    @property
    def battery_pct(self) -> int | None:
        """The battery as the base's whole percent (what SPEC's thresholds are written in), or None."""
        return None if self.battery is None else round(self.battery * 100)


_new_sensed = unchecked(Sensed)  # the edge's own values: every field is bounded by the packet's bytes
_CHECKED, _SEED = Form.CHECKED, Form.SEED


class TelemetryEdge:
    """Telemetry bytes of either form → `Sensed` values, in order (see the module docstring).

    A packet whose distance or turn since the last one taken is more than the robot can do in
    the time between them (`MAX_CM_PER_PACKET`, `MAX_TURN_DEG_PER_PACKET` a packet period) is
    dropped and counted (`implausible`): a false frame, found in damaged bytes, whose CRC-8 passed
    by chance (1 time in 256) - its random odometer would throw the estimate up to 1.28 m for a
    packet. After `RESYNC_AFTER` such packets in a row the readings have truly jumped (a base that
    restarted counts its yaw and odometer from 0 again): the next is taken as a new reference,
    as the first packet is (no turn, no distance).
    """

    __slots__ = ("_decoder", "_period", "_imu", "_heading", "_odometer", "_end", "_heard", "_rejected",
                 "_implausible")

    def __init__(self, period_s: float = TELEMETRY_PERIOD_S) -> None:
        self._decoder: Decoder[Telemetry] = Decoder(Telemetry)
        self._period = period_s
        self._imu: int | None = None  # the last IMU reading taken; None: the next packet is a reference
        self._heading = 0.0
        self._odometer: int | None = None  # the last checked packet's odometer; None after a seed one
        self._end: int | None = None  # stream offset just after the last packet taken
        self._heard: float | None = None  # when the last packet was taken
        self._rejected = 0  # implausible packets in a row
        self._implausible = 0

    @property
    def stats(self) -> DecoderStats:
        """The decoder's counters (packets, CRC failures, dropped bytes)."""
        return self._decoder.stats

    @property
    def implausible(self) -> int:
        """Packets dropped because they moved or turned more than the robot can (see the class)."""
        return self._implausible

    def feed(self, chunk: bytes, now: float) -> list[Sensed]:
        """The packets this chunk completes, converted; `now` is when it arrived (seconds, monotonic)."""
        located = self._decoder.feed_located(chunk)
        if len(located) == 1:  # a live line's chunk: one packet
            sensed = self._convert(*located[0], now)
            return [] if sensed is None else [sensed]
        converted = [self._convert(offset, packet, now) for offset, packet in located]
        return [sensed for sensed in converted if sensed is not None]

    def _convert(self, offset: int, packet: AnyTelemetry, now: float) -> Sensed | None:
        end, heard = self._end, self._heard
        lost = 0 if end is None or offset == end else max(0, round((offset - end) / TELEMETRY_SIZE))
        if heard is not None:  # a cut, or a line that drops the unread, leaves no bytes to count
            late = round((now - heard) / self._period) - 1
            if late > lost:
                lost = late
        checked = type(packet) is CheckedTelemetry  # the decoder's values are of its classes exactly
        imu = self._imu
        if imu is None or self._rejected >= RESYNC_AFTER:
            # a reference: no turn; a seed packet's delta is its own, a checked odometer needs a previous one
            turn_deg, moved_cm = 0, 0 if checked else packet.delta_cm
            recovered = False if lost else imu is None
        else:
            turn_deg = imu_delta_deg(imu, packet.imu_deg)
            if checked:
                previous = self._odometer
                moved_cm = 0 if previous is None else odometer_step(previous, packet.odometer_cm)
                recovered = previous is not None or not lost
            else:
                moved_cm, recovered = packet.delta_cm, not lost
            packets = lost + 1
            too_far = abs(moved_cm) > packets * MAX_CM_PER_PACKET
            if too_far or abs(turn_deg) > packets * MAX_TURN_DEG_PER_PACKET:
                self._rejected += 1
                self._implausible += 1
                return None
        self._rejected = 0
        self._end, self._heard, self._imu = offset + TELEMETRY_SIZE, now, packet.imu_deg
        self._odometer = packet.odometer_cm if checked else None
        if turn_deg:
            turn = math.radians(turn_deg)
            self._heading += turn
        else:
            turn = 0.0
        battery = None if packet.battery == BATTERY_UNKNOWN else packet.battery / 100
        return _new_sensed(
            packet.left / CM_PER_M, packet.right / CM_PER_M, packet.front / CM_PER_M, packet.back / CM_PER_M,
            self._heading, turn, moved_cm / CM_PER_M, bool(packet.button), packet.event, battery, lost,
            recovered, _CHECKED if checked else _SEED, math.radians(packet.imu_deg),
            packet.odometer_cm / CM_PER_M if checked else None,
        )
