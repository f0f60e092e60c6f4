"""The brain's periods and thresholds (SPEC §3-4), one frozen value built from the site's settings."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from rdbot.protocol import OBSTACLE_STOP_CM, SIDE_STOP_CM, Form
from rdbot.protocol.sensed import CM_PER_M


@dataclass(frozen=True, slots=True)
class BrainConfig:
    """Every period (s), distance (m) and angle (deg) the brain's behaviour depends on, and its wire form."""

    nav_step_s: float = 0.2  # one navigation step, and one command to the base, per period
    replan_s: float = 2.0  # replan the path this often while driving
    command_gap_s: float = 0.5  # never more than this between two commands (the base watchdog is 3 s)
    base_watchdog_s: float = 3.0  # the base stops on its own this long after the last command (SPEC §2)
    telemetry_period_s: float = 0.05  # the base sends a packet this often, in its own time (SPEC §1)
    command_repeats: int = 3  # hatch, unlock and LCD commands go out this many times (steps apart)
    telemetry_loss_s: float = 1.0  # no valid telemetry this long: alert, stop commanding motion
    pose_push_s: float = 0.2  # robot_pos while moving (at least 5 a second)
    idle_push_s: float = 1.0  # robot_pos and robot_status while standing still
    pose_save_s: float = 1.0  # the pose estimate is saved at most this often while it changes
    obstacle_m: float = OBSTACLE_STOP_CM / CM_PER_M  # front below this: the base has stopped (SPEC §2)
    clear_m: float = 0.30  # front at or above this counts as clear again (hysteresis)
    side_clear_m: float = 2 * SIDE_STOP_CM / CM_PER_M  # ...and both sides at or above this (the base
    # refuses FWD and BACK while a side is under SIDE_STOP_CM: waiting there would never end)
    clear_s: float = 0.6  # clear this long before driving on
    obstacle_wait_s: float = 5.0  # wait this long for an obstacle to move before evading
    evade_pivot_deg: float = 90.0  # pivot toward the freer side by this angle
    pivot_tolerance_deg: float = 10.0  # a pivot counts as done within this of its target
    pivot_timeout_s: float = 4.0  # give up waiting for a pivot after this long
    evade_advance_s: float = 1.0  # drive forward this long after the evasion pivot
    evade_window_s: float = 60.0  # repeated evasions are counted over this window
    evade_limit: int = 3  # this many evasions in the window without progress: hold and alert
    progress_m: float = 1.0  # getting this much closer to the goal counts as progress
    obstacle_mark_m: float = 0.5  # an obstacle that made the robot evade is remembered as this big...
    obstacle_memory_s: float = 120.0  # ...for this long: replans look for another way round it
    stall_s: float = 2.0  # driving this long with the odometry counting but nothing changing: a stall
    stall_min_m: float = 0.3  # ...if the odometry claims at least this far meanwhile
    stall_noise_m: float = 0.05  # a ranger changing by no more than this has not seen any motion
    stall_turn_deg: int = 2  # nor has the IMU, turning no more than this
    hold_min_s: float = 10.0  # a hold lasts at least this long before the way is tried again
    goal_reach_m: float = 0.30  # the goal is reached by odometry within this distance
    near_goal_m: float = 1.0  # the destination marker counts when seen this close to the goal
    marker_range_m: float = 2.5  # and no farther from the camera than this
    marker_fresh_s: float = 3.0  # a sighting this recent confirms arrival
    marker_wait_s: float = 4.0  # at the goal without the marker: scan this long, then tell staff
    scan_deg: float = 15.0  # scanning turns this far each way
    eta_speed_mps: float = 0.3  # the average speed an ETA is computed with
    clearance_m: float = 0.4  # plan this far from walls beyond the robot's radius (else half, else none)
    waypoint_spacing_m: float = 1.0  # long path segments are cut into pieces of at most this length
    smooth_path: bool = True  # line-of-sight smoothing of the planned waypoints
    wire: Form = Form.CHECKED  # the command form sent: "checked" (0xAC), or "seed" (0xAA) for an old base

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.type == "Form":
                forms = " or ".join(f'"{form}"' for form in Form)
                try:
                    object.__setattr__(self, f.name, Form(value))
                except ValueError:
                    raise ValueError(
                        f"brain setting {f.name} must be {forms} (the base firmware's command form), "
                        f"got {value!r}"
                    ) from None
                continue
            if f.type == "bool":
                if not isinstance(value, bool):
                    raise ValueError(f"brain setting {f.name} must be true or false, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"brain setting {f.name} must be a number, got {value!r}")
            if value <= 0:
                raise ValueError(f"brain setting {f.name} must be positive, got {value!r}")
            if f.type == "int" and not isinstance(value, int):
                raise ValueError(f"brain setting {f.name} must be a whole number, got {value!r}")
        if self.nav_step_s > self.command_gap_s:
            raise ValueError(
                f"brain setting nav_step_s ({self.nav_step_s}) must not exceed command_gap_s "
                f"({self.command_gap_s}): one command goes out per navigation step"
            )
        if self.clear_m < self.obstacle_m:
            raise ValueError(
                f"brain setting clear_m ({self.clear_m}) must be at least obstacle_m ({self.obstacle_m})"
            )

    @classmethod
    def from_settings(cls, settings: Mapping[str, Any] | None) -> BrainConfig:
        """The defaults overridden by a site's `[brain]` table; an unknown key is refused by name.

        Its `[brain.pins]` sub-table is the brain's wiring (`rdbot.brain.pins.BrainPins`), not a figure.
        """
        settings = {k: v for k, v in (settings or {}).items() if k != "pins"}
        if not settings:
            return cls()
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(settings) - known)
        if unknown:
            raise ValueError(
                f"unknown brain setting(s) {', '.join(unknown)}; known settings: {', '.join(sorted(known))}"
            )
        return cls(**dict(settings))
