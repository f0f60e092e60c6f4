"""The simulated sensors: four ultrasonic rangers, the MPU6050's gyro Z, and the phone camera.

- `Sonars`: each ranger traces a few rays across its cone from the robot's rim and reports the
  nearest echo in whole cm, with noise, occasional dropouts (no echo) and 200 when nothing answers.
- `Gyro`: raw int16 units, 131 LSB per °/s, positive clockwise seen from above (SPEC §1, §3), with
  a zero-rate bias that starts off and wanders, and white noise.
- `Camera`: forward-looking; reports a `Detection` (id, range and bearing from the robot's centre,
  yaw) for each marker in its field of view and range, facing the camera, with a clear line of sight.
  Its `stats` (`SightingStats`) compare what it reported with the truth. `rdbot.sim.frames.FrameCamera`
  sees the same markers through rendered frames and OpenCV instead.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np

from rdbot.geometry import Detection, wrap_angle
from rdbot.protocol import NO_ECHO_CM
from rdbot.sim.floor import Floor
from rdbot.sim.kernels import layout, rangers
from rdbot.sim.noise import NoiseStream

# Mounting of the rangers: left, right, front, back, as angles from the heading (clockwise positive).
_MOUNTS = (-math.pi / 2, math.pi / 2, 0.0, math.pi)


@dataclass(frozen=True, slots=True)
class SonarParams:
    """The ultrasonic rangers (HC-SR04 class)."""

    cone_deg: float = 15.0
    rays: int = 5
    min_cm: int = 2
    max_cm: int = NO_ECHO_CM
    noise_cm: float = 0.7
    noise_fraction: float = 0.01  # extra noise proportional to the distance
    dropout: float = 0.01  # chance that one reading gets no echo
    period_s: float = 0.05

    def __post_init__(self) -> None:
        if not (0 <= self.cone_deg < 90 and self.rays >= 1):
            raise ValueError(f"SonarParams: cone_deg must be in [0, 90) and rays >= 1, got {self}")
        if not 0 <= self.min_cm < self.max_cm <= 255:
            raise ValueError(f"SonarParams: need 0 <= min_cm < max_cm <= 255, got {self}")
        if not (0 <= self.dropout <= 1 and self.period_s > 0):
            raise ValueError(f"SonarParams: dropout must be in 0..1 and period_s positive, got {self}")


class Sonars:
    """The four rangers on the robot's rim; `sample` returns (left, right, front, back) in whole cm."""

    __slots__ = ("params", "_noise", "_dead", "_rig")

    def __init__(self, params: SonarParams, rim_m: float, noise: NoiseStream) -> None:
        self.params = params
        self._noise = noise
        half = math.radians(params.cone_deg) / 2
        spread = np.linspace(-half, half, params.rays) if params.rays > 1 else np.zeros(1)
        echo = np.empty(layout.ECHO_SIZE)
        echo[layout.E_RIM], echo[layout.E_MAX_M] = rim_m, params.max_cm / 100.0
        echo[layout.E_DROPOUT] = params.dropout
        echo[layout.E_NOISE_CM], echo[layout.E_NOISE_FRACTION] = params.noise_cm, params.noise_fraction
        echo[layout.E_MIN_CM], echo[layout.E_MAX_CM] = params.min_cm, params.max_cm
        self._dead = np.zeros(4, dtype=np.bool_)  # L, R, F, B: rangers that never answer
        # what kernels.rangers.read takes: mounts, the cone's spread, the dead rangers, the echo figures
        self._rig = (np.array(_MOUNTS), np.asarray(spread, dtype=np.float64), self._dead, echo)

    def disable(self, index: int) -> None:
        """Make ranger `index` (0..3: L, R, F, B) never answer."""
        self._dead[index] = True

    def sample(self, floor: Floor, x: float, y: float, theta: float, people: np.ndarray) -> tuple[int, ...]:
        """One reading of each ranger from the robot at (x, y, θ) among `people` (rows x, y, radius...)."""
        uniforms, u_at = self._noise.reserve_uniforms(4)  # per ranger: does it drop out, then its noise
        normals, n_at = self._noise.reserve(4)
        return rangers.read(floor.scene, floor.raster, people, (x, y, theta), self._rig,
                            (uniforms, u_at, normals, n_at))


@dataclass(frozen=True, slots=True)
class GyroParams:
    """The MPU6050's gyro Z (±250 °/s range)."""

    lsb_per_dps: float = 131.0
    bias_dps: float | None = None  # the zero-rate offset at start; None draws one (±bias_std_dps)
    bias_std_dps: float = 1.5
    bias_walk_dps: float = 0.01  # random walk of the bias, °/s per √s
    noise_dps: float = 0.1  # white noise of one sample, °/s

    def __post_init__(self) -> None:
        if not self.lsb_per_dps > 0:
            raise ValueError(f"GyroParams.lsb_per_dps must be positive, got {self.lsb_per_dps!r}")
        for name in ("bias_std_dps", "bias_walk_dps", "noise_dps"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"GyroParams.{name} must be 0 or more, got {getattr(self, name)!r}")


class Gyro:
    """The gyro Z's bias (wandering) and noise, in the body state; `kernels.glide` reads it."""

    __slots__ = ("params", "_state")

    def __init__(self, params: GyroParams, noise: NoiseStream, state: np.ndarray) -> None:
        self.params = params
        self._state = state
        bias = params.bias_std_dps * noise.normal() if params.bias_dps is None else params.bias_dps
        state[layout.BIAS] = bias
        state[layout.GYRO_NOISE] = params.noise_dps
        state[layout.LSB_PER_DPS] = params.lsb_per_dps
        state[layout.BIAS_RATE] = params.bias_walk_dps

    @property
    def bias_dps(self) -> float:
        """The true zero-rate offset now, °/s."""
        return float(self._state[layout.BIAS])


class MarkerLike(Protocol):
    """What the camera needs of a marker: its id, place on the wall and the direction it faces."""

    @property
    def id(self) -> int: ...

    @property
    def x(self) -> float: ...

    @property
    def y(self) -> float: ...

    @property
    def facing(self) -> float | None: ...


@dataclass(frozen=True, slots=True)
class CameraParams:
    """The phone camera looking forward, and its ArUco detection."""

    fov_deg: float = 60.0
    min_range_m: float = 0.3
    max_range_m: float = 2.5
    max_view_deg: float = 70.0  # a marker seen more obliquely than this is not decoded
    rate_hz: float = 4.0
    miss: float = 0.05  # chance a visible marker is not decoded in one frame (blur, glare)
    range_noise_m: float = 0.01
    range_noise_fraction: float = 0.015
    bearing_noise_deg: float = 1.0
    yaw_noise_deg: float = 3.0
    sight_margin_m: float = 0.12  # the sight line must be clear up to this close to the marker
    frames: bool = False  # render real frames and run rdbot.vision.detect on them (slow), not the shortcut
    marker_side_m: float = 0.15  # the printed squares' side, for rendered frames

    def __post_init__(self) -> None:
        if not (0 < self.fov_deg < 180 and 0 <= self.min_range_m < self.max_range_m):
            raise ValueError(f"CameraParams: need 0 < fov_deg < 180, min_range_m < max_range_m, got {self}")
        if not (self.rate_hz > 0 and 0 <= self.miss <= 1 and 0 < self.max_view_deg <= 90):
            raise ValueError(f"CameraParams: rate_hz > 0, miss in 0..1, max_view_deg in (0, 90], got {self}")
        if not (math.isfinite(self.marker_side_m) and self.marker_side_m > 0):
            raise ValueError(f"CameraParams.marker_side_m must be positive metres, got {self.marker_side_m}")


@dataclass(slots=True)
class SightingStats:
    """A camera's reports against the truth: markers in sight (in view, facing it, not hidden), how
    many it reported with their right id, ids it reported that were not in sight, and the errors."""

    frames: int = 0
    in_sight: int = 0
    detected: int = 0
    false_ids: int = 0
    range_error_sum_m: float = 0.0
    bearing_error_sum_deg: float = 0.0
    range_error_max_m: float = 0.0

    def record(self, truth: dict[int, tuple[float, float]], seen: Iterable[Detection]) -> None:
        """One frame: `truth` maps each marker in sight to its true (range m, bearing rad)."""
        self.frames += 1
        self.in_sight += len(truth)
        for detection in seen:
            if detection.marker_id not in truth or detection.range_m is None or detection.bearing is None:
                self.false_ids += detection.marker_id not in truth
                continue
            true_range, true_bearing = truth[detection.marker_id]
            self.detected += 1
            error = abs(detection.range_m - true_range)
            self.range_error_sum_m += error
            self.range_error_max_m = max(self.range_error_max_m, error)
            self.bearing_error_sum_deg += abs(math.degrees(wrap_angle(detection.bearing - true_bearing)))

    def as_dict(self) -> dict[str, float | int | None]:
        """The scenario report's figures: detection rate, false ids, mean and max sighting errors."""
        found = self.detected or None
        return {
            "frames": self.frames, "in_sight": self.in_sight, "detected": self.detected,
            "detection_rate": round(self.detected / self.in_sight, 3) if self.in_sight else None,
            "false_ids": self.false_ids,
            "range_error_mean_m": round(self.range_error_sum_m / found, 4) if found else None,
            "range_error_max_m": round(self.range_error_max_m, 4) if found else None,
            "bearing_error_mean_deg": round(self.bearing_error_sum_deg / found, 3) if found else None,
        }


class Camera:
    """Detections of the markers in sight from a pose (`see`), noise included."""

    __slots__ = ("params", "stats", "_noise", "_ids", "_xy", "_facing", "_max_view")

    def __init__(self, params: CameraParams, markers: Iterable[MarkerLike], noise: NoiseStream) -> None:
        self.params = params
        self.stats = SightingStats()
        self._noise = noise
        markers = list(markers)
        self._ids = [int(m.id) for m in markers]
        self._xy = np.array([(m.x, m.y) for m in markers], dtype=np.float64).reshape(-1, 2)
        self._facing = [m.facing for m in markers]
        self._max_view = math.radians(params.max_view_deg)

    @property
    def reach_m(self) -> float:
        """How far from the robot's centre anything this camera sees can be (people beyond cannot matter)."""
        return self.params.max_range_m

    def see(self, floor: Floor, x: float, y: float, theta: float, people: np.ndarray) -> list[Detection]:
        """What one frame shows from the robot at (x, y, θ), nearest marker first."""
        seen = []
        sight = self.in_sight(floor, x, y, theta, people)
        for k, range_m, bearing in sight:
            if self._noise.uniform() < self.params.miss:
                continue
            seen.append(self._measure(self._ids[k], range_m, bearing, self._facing[k], theta))
        self.stats.record({self._ids[k]: (r, b) for k, r, b in sight}, seen)
        return seen

    def in_sight(self, floor: Floor, x: float, y: float, theta: float, people: np.ndarray
                 ) -> list[tuple[int, float, float]]:
        """(index, true range, true bearing) of each marker a perfect camera sees, nearest first: in
        its field of view and range, facing it no more obliquely than max_view_deg, not hidden."""
        if not self._ids:
            return []
        p = self.params
        in_view, ranges, bearings = _in_view(self._xy, x, y, theta, p.min_range_m, p.max_range_m,
                                             math.radians(p.fov_deg) / 2)
        found = []
        for k in in_view.tolist():
            facing = self._facing[k]
            sight = theta + bearings[k]
            if facing is not None and abs(wrap_angle(facing - sight - math.pi)) >= self._max_view:
                continue
            clear_to = ranges[k] - p.sight_margin_m
            if floor.cast(x, y, sight, clear_to, people) < clear_to:
                continue
            found.append((k, float(ranges[k]), float(bearings[k])))
        return found

    def _measure(self, marker_id: int, range_m: float, bearing: float, facing: float | None, theta: float
                 ) -> Detection:
        p = self.params
        sigma = p.range_noise_m + p.range_noise_fraction * range_m
        noisy_range = max(0.01, range_m + sigma * self._noise.normal())
        noisy_bearing = bearing + math.radians(p.bearing_noise_deg) * self._noise.normal()
        yaw = None
        if facing is not None:
            yaw = wrap_angle(facing - theta - math.pi + math.radians(p.yaw_noise_deg) * self._noise.normal())
        return Detection(marker_id, float(noisy_range), float(wrap_angle(noisy_bearing)), yaw)


@numba.njit(cache=True)
def _in_view(
    xy: np.ndarray, x: float, y: float, theta: float, min_range: float, max_range: float, half_fov: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The points (rows of `xy`) within range of (x, y) and `half_fov` of heading θ, nearest first;
    and every point's range and bearing (in [-π, π), from the heading)."""
    count = xy.shape[0]
    ranges, bearings = np.empty(count), np.empty(count)
    inside = np.empty(count, np.int64)
    found = 0
    for k in range(count):
        dx, dy = xy[k, 0] - x, xy[k, 1] - y
        ranges[k] = math.hypot(dx, dy)
        bearings[k] = (math.atan2(dy, dx) - theta + math.pi) % (2.0 * math.pi) - math.pi
        if min_range <= ranges[k] <= max_range and abs(bearings[k]) <= half_fov:
            inside[found] = k
            found += 1
    picked = inside[:found]
    return picked[np.argsort(ranges[picked])], ranges, bearings
