"""The brain's views for people: the `/status` snapshot, the robot_pos message, recent alerts, the hatch.

Views are built when someone asks (`StatusView.snapshot`, on a `/status` call or a dashboard's
refresh) or at their own rate (`pose_message`, every `pose_push_s`), never per telemetry packet.
`noted` keeps the little they need that is not kept elsewhere: the last alerts and whether the
brain has opened the hatch.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

from rdbot.brain.config import BrainConfig
from rdbot.brain.intake import Intake
from rdbot.brain.pilot import Pilot
from rdbot.brain.pose import PoseKeeper
from rdbot.locate import Recalibration, RecalKind
from rdbot.mission import MissionMachine
from rdbot.protocol import Action, Command
from rdbot.vocab import Message

_RECENT_ALERTS = 20
_NO_SENSORS = ("left", "right", "front", "back")


class StatusView:
    """Views of the brain's parts (read, never changed here), with the recent alerts and the hatch."""

    def __init__(
        self, config: BrainConfig, intake: Intake, keeper: PoseKeeper, pilot: Pilot, mission: MissionMachine
    ) -> None:
        self._config = config
        self._intake = intake
        self._keeper = keeper
        self._pilot = pilot
        self._mission = mission
        self._alerts: deque[dict[str, Any]] = deque(maxlen=_RECENT_ALERTS)
        self.hatch_open = False  # the brain opened the hatch and the base has not relocked it

    def noted(self, commands: Sequence[Command], messages: Sequence[Message], now: float) -> None:
        """A tick's commands (the hatch) and messages (the alerts)."""
        if not commands and not messages:
            return
        for command in commands:
            if command.action is Action.OPEN_SERVO:
                self.hatch_open = True
            elif command.action is Action.CLOSE_SERVO:
                self.hatch_open = False
        for message in messages:
            if message.action == "alert":
                self._alerts.append({"at": now, **message.data})

    def pose_message(self) -> Message:
        """robot_pos: where the robot is, for the dashboards (the current order's patient sees it too)."""
        pose = self._keeper.pose
        order = self._mission.current_order
        data = {
            "x": pose.x,
            "y": pose.y,
            "angle": math.degrees(pose.theta),
            "uncertainty_m": self._keeper.position_error_m,
            "moving": self._pilot.moving,
        }
        return Message("robot_pos", data, room=order.room if order else None)

    def snapshot(self, now: float) -> dict[str, Any]:
        """The whole state for `/status` and dashboards at `now`, JSON-able (codes never included)."""
        keeper, pilot, intake = self._keeper, self._pilot, self._intake
        pose = keeper.pose
        uncertainty = keeper.uncertainty
        packet = intake.last
        status = self._mission.status()
        order = status["order"]
        remaining = pilot.remaining_m
        stats = intake.stats
        return {
            "state": status["state"],
            "x": pose.x,
            "y": pose.y,
            "angle": math.degrees(pose.theta),
            "sensors": packet.ranges_cm if packet else dict.fromkeys(_NO_SENSORS),
            "button": int(packet.button) if packet else None,
            "battery": packet.battery_pct if packet else None,
            "hatch": "open" if self.hatch_open else "locked",
            "order": order,
            "room": order["room"] if order else None,
            "destination": status["destination"],
            "eta_s": None if remaining is None else remaining / self._config.eta_speed_mps,
            "queue": status["queue"],
            "keypad_locked": status["keypad_locked"],
            "path": [[x, y] for x, y in pilot.path],
            "uncertainty_m": uncertainty.position_m,
            "uncertainty": uncertainty.as_dict(),
            "pilot": {"phase": pilot.phase.value, "guard": pilot.guard_phase.value, "marker": pilot.marker},
            "telemetry": {
                "ok": not intake.lost and packet is not None,
                "age_s": intake.age_s(now),
                "packets": stats.packets,
                "crc_failures": stats.crc_failures,
                "dropped_bytes": stats.dropped_bytes,
            },
            "alerts": list(self._alerts),
        }


def recalibration_data(fix: Recalibration) -> dict[str, Any]:
    """The recalibration message's data: the fix, and for an unknown marker why nothing changed."""
    data = fix.as_dict()
    if fix.kind is RecalKind.UNKNOWN_MARKER:
        data["msg"] = f"marker {fix.marker_id} is not in this site's registry: the pose is unchanged"
    return data
