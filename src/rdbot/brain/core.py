"""BrainCore: the brain's sans-I/O heart, wiring telemetry, localisation, the pilot and the mission.

Time, telemetry bytes, marker detections and staff/patient requests go in; command bytes for
the base, dashboard messages, records to persist and error texts come out (`BrainOutput`).
One command goes to the base every navigation step (`nav_step_s`) in every state, so the
base's watchdog stays fed; the pilot's motion, STOP or HEARTBEAT. See docs/brain.md.

This module is the assembly and the wiring between the parts, each in a module of its own:
`intake` (telemetry in, the line's state), `pose` (the estimate and the saved pose), `pilot` and
`safety` (driving), `stall`, `repeats`, `status` (the views for people) and `effects` (what a tick
produces). The wiring here: facts to the mission, its destination to the pilot, the obstacle
event and stalls to a STOP, and the tick's rhythm (navigation steps, pose pushes and saves).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rdbot.brain.config import BrainConfig
from rdbot.brain.effects import BrainOutput, Effects
from rdbot.brain.events import NavEvent, NavNotice
from rdbot.brain.intake import Intake, refusal
from rdbot.brain.pilot import Pilot
from rdbot.brain.pose import PoseKeeper
from rdbot.brain.repeats import Repeater
from rdbot.brain.safety import HEARTBEAT, OPEN_RANGES, STOP, Ranging
from rdbot.brain.stall import Stall, StallDetector
from rdbot.brain.status import StatusView, recalibration_data
from rdbot.chance import OS_CHANCE, Chance
from rdbot.geometry import Detection, Pose
from rdbot.locate import Localiser, RecalKind, SavedPose
from rdbot.locate.markers import check_detection
from rdbot.locate.walls import WallMatcher
from rdbot.mission import NOTHING, MissionConfig, MissionMachine, MissionState, Outcome, SavedMission
from rdbot.protocol import Action, Event
from rdbot.protocol.sensed import Sensed
from rdbot.sites.model import Site
from rdbot.vocab import Message, Request

__all__ = ["BrainCore", "BrainOutput"]


class BrainCore:
    """The brain, tick by tick; see the module docstring.

    `mission` defaults to a `MissionMachine` for the site's rooms; `restored` (a `SavedMission`
    from the store) is resumed on the first tick; `start` is the first pose estimate, else
    `last_pose` (the store's saved estimate, its errors grown: the robot may have moved while no
    brain was watching), else the home marker's calibrated pose.
    """

    def __init__(
        self,
        site: Site,
        config: BrainConfig | None = None,
        *,
        mission: MissionMachine | None = None,
        restored: SavedMission | None = None,
        start: Pose | None = None,
        last_pose: SavedPose | None = None,
        chance: Chance = OS_CHANCE,
    ) -> None:
        self._config = c = config or BrainConfig.from_settings(site.brain_settings)
        places = _mission_config(site)
        self._mission = mission or MissionMachine(site.room_markers, places, chance=chance)
        self._restored = restored
        self._markers = site.markers
        walls = WallMatcher(site.walls(), site.meters_per_pixel)
        resumed = last_pose if start is None else None
        if resumed is not None:
            localiser = Localiser.resumed(resumed)
        else:
            localiser = Localiser(start or self._markers[places.home_marker].pose)
        self._pose = PoseKeeper(c, localiser, walls, resumed=resumed)
        self._intake = Intake(c)
        self._pilot = Pilot(site.grid(), c)
        self._stalls = StallDetector(c)
        self._stall_told = False  # staff hear of the first stall of each leg
        self._repeats = Repeater(c.command_repeats)
        self._status = StatusView(c, self._intake, self._pose, self._pilot, self._mission)
        self._ranges: Ranging = OPEN_RANGES  # the last packet's (a Sensed carries its four ranges)
        self._now = 0.0
        self._next_step = 0.0
        self._next_push = 0.0
        self._leg: tuple[MissionState, int | None] = (self._mission.state, None)
        self._fx = Effects()
        self._run = chance.token_hex(4)  # audit ids stay unique across restarts
        self._audit_seq = 0

    # -- the tick ------------------------------------------------------------------------------------

    def tick(
        self,
        now: float,
        telemetry: bytes = b"",
        detections: Sequence[Detection] = (),
        requests: Sequence[Request] = (),
    ) -> BrainOutput:
        """Everything that arrived since the last tick, at time `now` (seconds, monotonic)."""
        self._fx = fx = Effects()
        self._now = now
        c = self._config
        if self._intake.started_at is None:
            self._intake.started_at = self._next_step = self._next_push = now
            if self._restored is not None:
                self._apply(self._mission.restore(self._restored, now))
        intake = self._intake
        if telemetry:
            for packet in intake.feed(bytes(telemetry), now):
                self._on_telemetry(packet, now)
        overdue = intake.overdue(now)  # packets come only through `feed`: the same all this tick
        if overdue:  # lost packets: the base drives on
            self._pose.coast(now - intake.heard_at, self._ranges.front)
        for request in requests:
            self._on_request(request, now)
        for detection in detections:
            self._on_detection(detection, now)
        silence = self._intake.silence(now)
        if silence is not None:
            self._alert(f"no valid telemetry from the base for {silence:.1f} s: no motion until it is back",
                        "telemetry_lost")
        outcome = self._mission.tick(now)
        if outcome is not NOTHING:  # most ticks: nothing falls due
            self._apply(outcome)
        if now >= self._next_step:
            self._next_step = max(self._next_step + c.nav_step_s, now)
            self._nav_step(now)
        commands = fx.commands
        self._pose.commanded(commands, heard=not overdue)
        record = self._pose.save(now, self._mission.state, self._ranges.front)
        if record is not None:
            fx.records.append(record)
        if now >= self._next_push:
            self._next_push = now + (c.pose_push_s if self._pilot.moving else c.idle_push_s)
            fx.messages.append(self._status.pose_message())
        if commands or fx.messages:  # most ticks between navigation steps: neither
            self._status.noted(commands, fx.messages, now)
        for command in commands:
            self._stalls.commanded(command)
        return fx.output(c.wire)

    def _apply(self, outcome: Outcome) -> None:
        """Collect a mission outcome and point the pilot at the mission's destination."""
        self._fx.add(outcome)
        for command in outcome.base_commands:
            self._repeats.sent(command)
        leg = (self._mission.state, self._mission.destination)
        if leg == self._leg:
            return
        self._leg = leg
        self._stall_told = False
        marker_id = leg[1]
        if marker_id is None:
            self._pilot.stand()
            return
        marker = self._markers.get(marker_id)
        if marker is None:
            self._alert(f"the mission's destination marker {marker_id} is not in this site's registry")
            self._pilot.stand()
            return
        self._pilot.go_to(marker_id, marker.pose, self._now)

    # -- inputs --------------------------------------------------------------------------------------

    def _on_telemetry(self, packet: Sensed, now: float) -> None:
        previous = self._intake.take(packet, now)
        self._ranges = packet
        pose = self._pose.odometry(packet, now)
        stall = self._stalls.observe(packet, packet.turn, packet.delta, pose, now)
        if stall is not None:
            pose = self._on_stall(stall, now)
        if previous is not None:
            pose = self._pose.match_walls(packet, pose)
        if self._intake.back():
            self._pilot.replan_soon(now)
            self._fx.tell("telemetry_back", "telemetry is back: resuming", pose)
        if previous is not None and packet.event is previous.event and packet.button == previous.button \
                and packet.battery == previous.battery:
            return  # nothing new for the mission (the common case)
        new_event = previous is None or packet.event != previous.event
        if new_event and packet.event is Event.OBSTACLE:
            self._fx.commands.append(STOP)  # at once, not at the next nav step: the base has stopped,
            self._on_notices(self._pilot.obstacle(packet, now), now)  # make it stay so
        if new_event and packet.event is Event.HATCH_OPENED:
            self._status.hatch_open = False
            self._repeats.cancel(Action.UNLOCK, Action.OPEN_SERVO)  # done: the base has relocked
            self._apply(self._mission.hatch_opened(now))
        if previous is None or packet.button != previous.button:
            self._apply(self._mission.tray(bool(packet.button), now))
        if previous is None or packet.battery != previous.battery:
            self._apply(self._mission.battery(packet.battery_pct, now))  # the mission counts in percent

    def _on_stall(self, stall: Stall, now: float) -> Pose:
        """Stop, take back the odometry counted for nothing, tell staff (once a leg), let the guard evade."""
        self._fx.commands.append(STOP)
        pose = self._pose.hold(stall.pose)
        text = (
            f"the robot seems stuck at ({pose.x:.1f}, {pose.y:.1f}): driven {now - stall.since:.0f} s"
            f" with the odometry counting {stall.claimed_m:.1f} m but no sensor changing; stopped"
        )
        if self._pilot.stalled(now):
            text += ", it will back off and go round"
        if self._stall_told:
            self._fx.tell("stalled", text, pose)
        else:
            self._stall_told = True
            self._alert(text, "stalled")
        return pose

    def _on_request(self, request: Request, now: float) -> None:
        refused = refusal(request)
        if refused is not None:
            self._fx.refuse(refused, None)
            return
        self._apply(self._mission.request(request, now))  # bad input is refused there, as an Outcome

    def _on_detection(self, detection: Detection, now: float) -> None:
        if self._intake.overdue(now) or self._pose.reconciling:
            self._sighted_only(detection, now)
            return
        try:
            fix = self._pose.recalibrate(detection, self._markers, now)
        except (ValueError, AttributeError) as exc:
            self._fx.refuse(f"marker detection refused: {exc}", None)
            return
        self._fx.messages.append(Message("recalibration", recalibration_data(fix), staff_only=True))
        if fix.kind is RecalKind.UNKNOWN_MARKER:
            return
        pose = self._pose.pose
        self._fx.messages.append(self._status.pose_message())
        if fix.correction_m > self._config.goal_reach_m:
            self._pilot.replan_soon(now)
        self._pilot.saw(fix.marker_id, detection.range_m, pose, now)

    def _sighted_only(self, detection: Detection, now: float) -> None:
        """A sighting while packets are lost (or before a resumed brain's first): it counts for the arrival,
        but does not move the pose.

        The estimate lacks the distance the lost packets carry (the odometer brings it with the next
        good one, or the seed form's gap fill): a fix now would pull the estimate to where the robot
        is, and that distance would then be added on top, putting the estimate ahead by it at every
        fix made in a gap - and teaching the odometry scale that the base over-reports. So does a
        resumed brain's estimate before its first packet lack what the base did unseen.
        """
        try:
            check_detection(detection)
        except (ValueError, AttributeError) as exc:
            self._fx.refuse(f"marker detection refused: {exc}", None)
            return
        if detection.marker_id in self._markers:
            self._pilot.saw(detection.marker_id, detection.range_m, self._pose.pose, now)

    # -- navigation ----------------------------------------------------------------------------------

    def _nav_step(self, now: float) -> None:
        if self._intake.lost:
            self._fx.commands.append(STOP if self._pilot.moving else HEARTBEAT)
            return
        step = self._pilot.step(self._pose.pose, self._ranges, now, placed=self._pose.confirmed)
        self._fx.commands.append(step.command)
        self._fx.commands += self._repeats.due()
        self._on_notices(step.notices, now)

    def _on_notices(self, notices: Sequence[NavNotice], now: float) -> None:
        for notice in notices:
            if notice.event is NavEvent.ARRIVED and self._pilot.marker is not None:
                self._apply(self._mission.arrived(self._pilot.marker, now))
            elif notice.event is NavEvent.NO_MARKER:
                self._apply(self._mission.reached_without_marker(now))
            elif notice.alert:
                self._alert(notice.detail, kind=str(notice.event))
            else:
                self._fx.tell(str(notice.event), notice.detail, self._pose.pose)

    def _alert(self, text: str, kind: str = "brain") -> None:
        """Tell staff at once and keep it in the audit trail."""
        order = self._mission.current_order
        self._audit_seq += 1
        audit_id = f"brain-{self._run}-{self._audit_seq}"
        self._fx.alert(text, kind, order.id if order else None, audit_id, self._now)

    # -- the status snapshot -------------------------------------------------------------------------

    @property
    def telemetry_implausible(self) -> int:
        """Telemetry packets the wire's edge dropped as moving or turning more than the robot can."""
        return self._intake.implausible

    def snapshot(self) -> dict[str, Any]:
        """The whole state for `/status` and dashboards, JSON-able (codes never included)."""
        return self._status.snapshot(self._now)


def _mission_config(site: Site) -> MissionConfig:
    """The site's [mission] settings with its kitchen and home markers (the kitchen first if it is home)."""
    homes = sorted(site.home_markers, key=lambda m: (m != site.kitchen_marker, m))
    places = {"kitchen_marker": site.kitchen_marker, "home_markers": tuple(homes)}
    return MissionConfig.from_settings(places | dict(site.mission_settings))
