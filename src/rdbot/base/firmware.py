"""The base firmware's C++ core (firmware/base/core), built for this machine and driven from Python.

`FirmwareBase` loads the host build of the core (a shared library, `make -C firmware/base host`)
with ctypes and puts it behind the Python `BaseController`'s interface: `tick(now, received,
readings)` returns the same `Outputs`. The differential tests run both on the same inputs; the
golden-vector tests check its codec (`FirmwareCodec`). It needs a source checkout (the firmware
folder is not part of the installed package): `build_host_library()` runs make there.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
from pathlib import Path

from rdbot.base.centering import CenteringRule
from rdbot.base.config import BaseConfig
from rdbot.base.controller import BaseMode, BaseStats
from rdbot.base.fixed import Fixed
from rdbot.base.hal import Outputs, Readings, WheelDrive
from rdbot.protocol import BATTERY_UNKNOWN, Action, Command, DecoderStats

FIRMWARE_DIR = Path(__file__).resolve().parents[3] / "firmware" / "base"
LIBRARY = FIRMWARE_DIR / "build" / "host" / "librdbase.so"

_MODES = (BaseMode.CALIBRATING, BaseMode.STOPPED, BaseMode.FORWARD, BaseMode.BACKWARD, BaseMode.PIVOT_LEFT,
          BaseMode.PIVOT_RIGHT, BaseMode.OBSTACLE_STOP, BaseMode.WATCHDOG_STOP, BaseMode.DELIVERY)
_RULES = (CenteringRule.WALL_LEFT, CenteringRule.WALL_RIGHT, CenteringRule.INTERSECTION,
          CenteringRule.CENTRED, CenteringRule.TRACKING)
_U8, _I16 = ctypes.c_uint8, ctypes.c_int16


class _Sensors(ctypes.Structure):
    _fields_ = [("left_cm", _U8), ("right_cm", _U8), ("front_cm", _U8), ("back_cm", _U8),
                ("gyro_z_raw", _I16), ("button", _U8), ("battery_pct", _U8)]


class _Wheel(ctypes.Structure):
    _fields_ = [("pwm", _U8), ("forward", _U8), ("brake", _U8)]


class _Actuators(ctypes.Structure):
    _fields_ = [("left", _Wheel), ("right", _Wheel), ("servo_deg", _U8), ("lcd", (ctypes.c_char * 17) * 2),
                ("tx", _U8 * 12), ("tx_length", _U8)]


class _Telemetry(ctypes.Structure):
    _fields_ = [("left", _U8), ("right", _U8), ("front", _U8), ("back", _U8), ("imu_deg", _I16),
                ("button", _U8), ("event", _U8), ("distance", _U8), ("battery", _U8)]


def build_host_library() -> Path:
    """Build (or bring up to date) the host library with make; raises RuntimeError with make's output."""
    result = subprocess.run(["make", "-C", str(FIRMWARE_DIR), "host"], capture_output=True, text=True)
    if result.returncode:
        raise RuntimeError(f"make -C {FIRMWARE_DIR} host failed:\n{result.stdout}{result.stderr}")
    return LIBRARY


def load_library(path: Path | None = None) -> ctypes.CDLL:
    """The host library at `path` (default: $RDBOT_FIRMWARE_LIB, else the checkout's build), typed."""
    path = Path(path or os.environ.get("RDBOT_FIRMWARE_LIB") or LIBRARY)
    if not path.exists():
        raise FileNotFoundError(f"no firmware host library at {path}: run `make -C {FIRMWARE_DIR} host`")
    lib = ctypes.CDLL(str(path))
    ptr, u8p = ctypes.c_void_p, ctypes.POINTER(_U8)
    signatures = {
        "rd_size": ([], ctypes.c_uint32), "rd_init": ([ptr], None), "rd_imu_missing": ([ptr], None),
        "rd_tick": ([ptr, ctypes.c_uint32, ctypes.c_char_p, ctypes.c_uint16, ctypes.POINTER(_Sensors),
                     ctypes.POINTER(_Actuators)], None),
        "rd_state": ([ptr, ctypes.POINTER(ctypes.c_int32)], None), "rd_yaw": ([ptr], ctypes.c_int64),
        "rd_gyro_sum": ([ptr], ctypes.c_int32), "rd_crc8": ([ctypes.c_char_p, _U8], _U8),
        "rd_encode_telemetry": ([ctypes.POINTER(_Telemetry), _U8, u8p], None),
        "rd_decoder_size": ([], ctypes.c_uint32), "rd_decoder_init": ([ptr], None),
        "rd_decode": ([ptr, ctypes.c_char_p, ctypes.c_uint32, ctypes.POINTER(ctypes.c_int32),
                       ctypes.c_uint32], ctypes.c_uint32),
        "rd_decoder_stats": ([ptr, ctypes.POINTER(ctypes.c_uint32)], None),
        "rd_battery_percent": ([ctypes.c_uint16], _U8),
        "rd_lcd_message": ([ctypes.c_int32, ctypes.c_char_p], _U8),
        "rd_config": ([ctypes.c_char_p], ctypes.c_int64),
    }
    for name, (args, result) in signatures.items():
        function = getattr(lib, name)
        function.argtypes, function.restype = args, result
    return lib


class FirmwareBase:
    """The C++ core behind `BaseController`'s interface: `tick` and its read-only state.

    Its figures are compiled in (firmware/base/core/config.h): `BaseConfig()`'s defaults.
    """

    config = BaseConfig()
    _fixed = Fixed.of(config)

    def __init__(self, library: ctypes.CDLL | None = None) -> None:
        self._lib = lib = library or load_library()
        self._memory = ctypes.create_string_buffer(lib.rd_size())
        lib.rd_init(self._memory)
        self._sensors = _Sensors()
        self._out = _Actuators()
        self._state = (ctypes.c_int32 * 16)()
        self._last: float | None = None

    def imu_missing(self) -> None:
        """Tell the core the IMU did not answer at start (it shows an error and refuses to move)."""
        self._lib.rd_imu_missing(self._memory)

    def tick(self, now: float, received: bytes, readings: Readings) -> Outputs:
        """Advance to `now` (seconds, monotonic; the core takes it in whole µs, wrapping as micros() does)."""
        if self._last is not None and now < self._last:
            raise ValueError(f"tick time went backwards: {now} s after {self._last} s; pass monotonic time")
        self._last = now
        s = self._sensors
        s.left_cm, s.right_cm, s.front_cm, s.back_cm = (readings.left_cm, readings.right_cm,
                                                        readings.front_cm, readings.back_cm)
        s.gyro_z_raw, s.button = readings.gyro_z_raw, readings.button
        s.battery_pct = BATTERY_UNKNOWN if readings.battery_pct is None else readings.battery_pct
        out = self._out
        received = bytes(received)
        for start in range(0, max(len(received), 1), 65535):  # the core takes up to 65535 bytes a tick
            chunk = received[start:start + 65535]
            self._lib.rd_tick(self._memory, round(now * 1_000_000) & 0xFFFF_FFFF, chunk, len(chunk), s, out)
        left, right = out.left, out.right
        return Outputs(bytes(out.tx[:out.tx_length]),
                       WheelDrive(left.pwm, bool(left.forward), bool(left.brake)),
                       WheelDrive(right.pwm, bool(right.forward), bool(right.brake)), out.servo_deg,
                       (out.lcd[0].value.decode("ascii"), out.lcd[1].value.decode("ascii")))

    def _read_state(self) -> tuple[int, ...]:
        self._lib.rd_state(self._memory, self._state)
        return tuple(self._state)

    @property
    def mode(self) -> BaseMode:
        """What the base is doing now."""
        return _MODES[self._read_state()[0]]

    @property
    def calibrated(self) -> bool:
        """Whether the gyro bias is known (motion is refused until it is)."""
        return bool(self._read_state()[1])

    @property
    def wheels_pwm(self) -> tuple[int, int]:
        """The ramped signed PWM of the left and right wheels."""
        state = self._read_state()
        return state[2], state[3]

    @property
    def centering_rule(self) -> CenteringRule:
        """The wall-centering rule of the last update."""
        return _RULES[self._read_state()[4]]

    @property
    def stats(self) -> BaseStats:
        """Command and safety counters since start."""
        return BaseStats(*self._read_state()[5:10])

    @property
    def protocol_stats(self) -> DecoderStats:
        """The command decoder's counters (the core has no telemetry-side fields: those read 0)."""
        bytes_in, packets, dropped, crc, unknown, refused = self._read_state()[10:16]
        return DecoderStats(bytes_in=bytes_in, packets=packets, dropped_bytes=dropped, crc_failures=crc,
                            unknown_actions=unknown, seed_refused=refused)

    @property
    def yaw_deg(self) -> float:
        """Integrated yaw since start, degrees, positive clockwise seen from above (not wrapped)."""
        return self.yaw_raw / self._fixed.yaw_degree

    @property
    def gyro_bias_raw(self) -> float:
        """The gyro Z bias measured at start-up, raw units (0 until calibrated)."""
        return self.gyro_sum_raw / self.config.calibration_samples if self.calibrated else 0.0

    @property
    def yaw_raw(self) -> int:
        """The integrated yaw in the core's unit (`Fixed.yaw_degree` per degree)."""
        return int(self._lib.rd_yaw(self._memory))

    @property
    def gyro_sum_raw(self) -> int:
        """The sum of the calibration's gyro samples."""
        return int(self._lib.rd_gyro_sum(self._memory))


class FirmwareCodec:
    """The core's wire codec on its own: the command decoder (both forms), the telemetry encoder, CRC-8."""

    def __init__(self, library: ctypes.CDLL | None = None) -> None:
        self._lib = lib = library or load_library()
        self._decoder = ctypes.create_string_buffer(lib.rd_decoder_size())
        lib.rd_decoder_init(self._decoder)

    def crc8(self, data: bytes) -> int:
        """CRC-8 (poly 0x07, init 0) of up to 255 bytes."""
        return int(self._lib.rd_crc8(bytes(data), len(data)))

    def decode(self, data: bytes) -> list[tuple[Command, bool]]:
        """Feed bytes; the commands they complete, each with True when it came in the checked 0xAC form."""
        data = bytes(data)
        room = len(data) // 6 + 1
        out = (ctypes.c_int32 * (3 * room))()
        found = self._lib.rd_decode(self._decoder, data, len(data), out, room)
        return [(Command(Action(out[3 * i]), out[3 * i + 1]), bool(out[3 * i + 2])) for i in range(found)]

    @property
    def stats(self) -> DecoderStats:
        """The decoder's counters so far."""
        values = (ctypes.c_uint32 * 6)()
        self._lib.rd_decoder_stats(self._decoder, values)
        return DecoderStats(bytes_in=values[0], packets=values[1], dropped_bytes=values[2],
                            crc_failures=values[3], unknown_actions=values[4], seed_refused=values[5])

    def telemetry(self, left: int, right: int, front: int, back: int, imu_deg: int, button: int, event: int,
                  distance: int, battery: int, *, checked: bool = False) -> bytes:
        """The 12 bytes the core sends (distance: the int8 delta for 0xBB, the uint8 odometer for 0xBC)."""
        fields = _Telemetry(left, right, front, back, imu_deg, button, event, distance & 0xFF, battery)
        out = (_U8 * 12)()
        self._lib.rd_encode_telemetry(fields, int(checked), out)
        return bytes(out)

    def battery_percent(self, adc: int) -> int:
        """The core's battery percent for a 10-bit ADC reading (255 = no divider)."""
        return int(self._lib.rd_battery_percent(adc))

    def lcd_message(self, message_id: int) -> tuple[str, str] | None:
        """The core's two LCD lines for a message id, None for an unknown id."""
        buffer = ctypes.create_string_buffer(34)
        if not self._lib.rd_lcd_message(message_id, buffer):
            return None
        raw = buffer.raw
        return raw[:16].decode("ascii"), raw[17:33].decode("ascii")

    def config(self, name: str) -> int | None:
        """A compiled figure of firmware/base/core/config.h by its rdbot.base.fixed name, None if unknown."""
        value = int(self._lib.rd_config(name.encode("ascii")))
        return None if value == -(2**63) else value
