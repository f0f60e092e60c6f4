"""Mission figures (SPEC §4): queue size, code length, keypad lockout, leg timeout, battery levels."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any


@dataclass(frozen=True, slots=True)
class MissionConfig:
    """Every mission threshold in one value; seconds and percent."""

    queue_limit: int = 5  # orders waiting behind the current one (first firmware: 5)
    code_digits: int = 6  # the delivery code; the LCD shows at most 6 stars
    keypad_attempts: int = 5  # wrong codes in a row that lock the keypad
    keypad_lockout_s: float = 300.0  # how long the keypad stays locked (staff may unlock sooner)
    leg_timeout_s: float = 600.0  # a moving leg not finished by then fails (SPEC: 10 minutes)
    reassert_s: float = 2.0  # at the door, UNLOCK / OPEN_SERVO is sent again this often
    battery_low_pct: int = 20  # at home below this: NEEDS_CHARGE
    battery_charged_pct: int = 80  # NEEDS_CHARGE ends at or above this
    battery_critical_pct: int = 10  # en route below this: abort and go home
    kitchen_marker: int = 29
    home_markers: tuple[int, ...] = (29, 0)  # the first firmware accepted 0 or 29 as home

    def __post_init__(self) -> None:
        _check_int("queue_limit", self.queue_limit, 0, 1000)
        _check_int("code_digits", self.code_digits, 4, 6)
        _check_int("keypad_attempts", self.keypad_attempts, 1, 100)
        _check_seconds("keypad_lockout_s", self.keypad_lockout_s)
        _check_seconds("leg_timeout_s", self.leg_timeout_s)
        _check_seconds("reassert_s", self.reassert_s)
        for name in ("battery_low_pct", "battery_charged_pct", "battery_critical_pct"):
            _check_int(name, getattr(self, name), 0, 100)
        if not self.battery_critical_pct <= self.battery_low_pct <= self.battery_charged_pct:
            raise ValueError(
                "battery levels must satisfy battery_critical_pct <= battery_low_pct <= battery_charged_pct,"
                f" got {self.battery_critical_pct}, {self.battery_low_pct}, {self.battery_charged_pct}"
            )
        _check_int("kitchen_marker", self.kitchen_marker, 0, 249)
        if isinstance(self.home_markers, str | bytes) or not self.home_markers:
            raise ValueError(
                "mission setting home_markers must be a non-empty list of marker ids,"
                f" got {self.home_markers!r}"
            )
        object.__setattr__(self, "home_markers", tuple(self.home_markers))
        for marker in self.home_markers:
            _check_int("home_markers", marker, 0, 249)

    @property
    def home_marker(self) -> int:
        """The marker the robot drives to when it goes home."""
        return self.home_markers[0]

    @property
    def kitchen_is_home(self) -> bool:
        """Whether the kitchen is the home base (the first deployment's marker 29)."""
        return self.kitchen_marker in self.home_markers

    @classmethod
    def from_settings(cls, settings: Mapping[str, Any]) -> MissionConfig:
        """Build from a site file's `[mission]` table; unknown keys are an error naming the known ones."""
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(settings) - set(known))
        if unknown:
            raise ValueError(f"unknown mission setting(s) {unknown}: known settings are {known}")
        return cls(**settings)


def _check_int(name: str, value: Any, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"mission setting {name} must be a whole number in {low}..{high}, got {value!r}")


def _check_seconds(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < 86400:
        raise ValueError(f"mission setting {name} must be a number of seconds in (0, 86400), got {value!r}")
