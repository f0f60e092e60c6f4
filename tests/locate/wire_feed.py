"""Feed a Localiser telemetry-like readings (int16 IMU degrees, cm), converted as the wire's edge does."""

import math
import weakref

from rdbot.locate import Localiser
from rdbot.protocol.sensed import CM_PER_M, imu_delta_deg

_LAST_IMU: weakref.WeakKeyDictionary[Localiser, int] = weakref.WeakKeyDictionary()


def feed(loc: Localiser, imu_deg: int, delta_cm: int, now: float):
    """One packet: the first IMU reading of a localiser only sets the reference, as at the edge."""
    previous = _LAST_IMU.get(loc)
    _LAST_IMU[loc] = imu_deg
    turn = 0.0 if previous is None else math.radians(imu_delta_deg(previous, imu_deg))
    return loc.update(turn, delta_cm / CM_PER_M, now)
