"""BrainCore: the brain's sans-I/O heart, wiring telemetry, localisation, the pilot and the mission.

Time, telemetry bytes, marker detections and staff/patient requests go in; command bytes for
the base, dashboard messages, records to persist and error texts come out (`BrainOutput`).
One command goes to the base every navigation step (`nav_step_s`) in every state, so the
base's watchdog stays fed; the pilot's motion, STOP or HEARTBEAT. See docs/brain.md.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from rdbot.brain.config import BrainConfig
from rdbot.brain.events import NavEvent, NavNotice
from rdbot.brain.pilot import Pilot
from rdbot.brain.repeats import Repeater
from rdbot.brain.safety import HEARTBEAT, OPEN_RANGES, STOP, Ranges
from rdbot.brain.stall import Stall, StallDetector
from rdbot.chance import OS_CHANCE, Chance
from rdbot.geometry import Detection, Pose, wrap_angle
from rdbot.locate import Localiser, Recalibration, RecalKind, SavedPose
from rdbot.locate.markers import check_detection
from rdbot.locate.walls import WallMatcher
from rdbot.mission import AuditEvent, MissionConfig, MissionMachine, MissionState, Outcome, SavedMission
from rdbot.protocol import Action, Command, Event, Form
from rdbot.protocol.sensed import Sensed, TelemetryEdge
from rdbot.sites.model import Site
from rdbot.vocab import SYSTEM, Actor, Message, Record, Request, Role

_RECENT_ALERTS = 20
_SAVE_MOVED_M = 0.01  # the saved pose is rewritten only once the estimate has moved this far...
_SAVE_TURNED = math.radians(1.0)  # ...or turned this much
_PIVOTS = {Action.RIGHT: 1.0, Action.LEFT: -1.0}  # the way each pivot turns θ
_MOTIONS = frozenset({*_PIVOTS, Action.FWD, Action.BACK, Action.STOP, Action.UNLOCK})  # each ends the last
_CRUISE_SMOOTHING = 0.1  # weight of each packet in the running odometry per packet of a drive
_OVERDUE_PERIODS = 1.5  # no telemetry for this many periods: a packet was lost
_STRAIGHT = math.radians(1.0)  # a packet turning at most this much (one IMU degree) goes straight


@dataclass(frozen=True, slots=True)
class BrainOutput:
    """One tick's effects: persist `records` first, then send `command` and `messages`."""

    command: bytes  # zero or more commands, in order, in the site's wire form
    messages: tuple[Message, ...] = ()
    records: tuple[Record, ...] = ()
    errors: tuple[str, ...] = ()


class _Collect:
    """What the tick being handled has produced so far."""

    def __init__(self) -> None:
        self.commands: list[Command] = []
        self.messages: list[Message] = []
        self.records: list[Record] = []
        self.errors: list[str] = []

    def add(self, outcome: Outcome) -> None:
        self.messages += outcome.messages
        self.records += outcome.records
        self.commands += outcome.base_commands
        if outcome.error:
            self.errors.append(outcome.error)

    def output(self, form: Form) -> BrainOutput:
        command = b"".join(c.to_bytes(form) for c in self.commands)
        return BrainOutput(command, tuple(self.messages), tuple(self.records), tuple(self.errors))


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
        self._site = site
        self._config = config or BrainConfig.from_settings(site.brain_settings)
        self._home = _mission_config(site).home_marker
        self._mission = mission or MissionMachine(site.room_markers, _mission_config(site), chance=chance)
        self._restored = restored
        self._markers = site.markers
        if start is None and last_pose is not None:
            self._localiser = Localiser.resumed(last_pose)
        else:
            self._localiser = Localiser(start or self._markers[self._home].pose)
        self._stalls = StallDetector(self._config)
        self._stall_told = False  # staff hear of the first stall of each leg
        self._saved: tuple[Pose, MissionState] | None = None  # the pose last saved, and the state then
        self._next_save = 0.0
        self._pivot_to: tuple[float, float] | None = None  # a pivot under way: (heading it ends at, its way)
        self._driving = False  # FWD was the last motion sent: the base drives on until its watchdog
        self._base_driving = False  # FWD was the last motion sent while telemetry came: the base heard it
        self._cruise_m = 0.0  # metres per telemetry packet while driving forward (the base's own time)
        self._save_now = False
        self._walls = WallMatcher(site.walls(), site.meters_per_pixel)
        self._grid = site.grid()
        self._pilot = Pilot(self._grid, self._config)
        # The wire's edge: past it, metres, radians and fractions.
        self._edge = TelemetryEdge(self._config.telemetry_period_s)
        self._telemetry: Sensed | None = None
        self._ranges = OPEN_RANGES
        self._heard_at: float | None = None  # the last valid telemetry packet
        self._lost = False
        self._started_at: float | None = None
        self._now = 0.0
        self._next_step = 0.0
        self._next_push = 0.0
        self._leg: tuple[MissionState, int | None] = (self._mission.state, None)
        self._hatch_open = False
        self._alerts: deque[dict[str, Any]] = deque(maxlen=_RECENT_ALERTS)
        self._repeats = Repeater(self._config.command_repeats)
        self._fx = _Collect()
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
        self._fx = fx = _Collect()
        self._now = now
        if self._started_at is None:
            self._started_at = self._next_step = self._next_push = now
            if self._restored is not None:
                self._apply(self._mission.restore(self._restored, now))
        for packet in self._edge.feed(bytes(telemetry), now):
            self._on_telemetry(packet, now)
        if self._heard_at is not None and self._overdue(now) and self._base_driving:
            self._localiser.coast(self._coast_m(now - self._heard_at))  # lost packets: the base drives on
        for request in requests:
            self._on_request(request, now)
        for detection in detections:
            self._on_detection(detection, now)
        self._check_link(now)
        self._apply(self._mission.tick(now))
        if now >= self._next_step:
            self._next_step = max(self._next_step + self._config.nav_step_s, now)
            self._nav_step(now)
        self._track_motion(fx.commands)
        self._save_pose(now)
        if now >= self._next_push:
            period = self._config.pose_push_s if self._pilot.moving else self._config.idle_push_s
            self._next_push = now + period
            fx.messages.append(self._pose_message())
        self._track_hatch(fx.commands)
        for command in fx.commands:
            self._stalls.commanded(command)
        for message in fx.messages:
            if message.action == "alert":
                self._alerts.append({"at": now, **message.data})
        return fx.output(self._config.wire)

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
        previous = self._telemetry
        self._telemetry = packet
        self._heard_at = now
        self._ranges = Ranges.of(packet)
        delta, guessed = packet.delta, self._gap_fill(packet)
        pose = self._localiser.update(packet.turn, delta + guessed, now, guessed_m=guessed)
        if self._driving:  # per packet: a checked packet after a loss carries the lost ones' distance too
            self._cruise_m += _CRUISE_SMOOTHING * (delta / (1 + packet.lost) - self._cruise_m)
        stall = self._stalls.observe(self._ranges, packet.turn, delta, pose, now)
        if stall is not None:
            pose = self._on_stall(stall, pose, now)
        going_straight = previous is not None and abs(packet.turn) <= _STRAIGHT
        if going_straight and delta > 0:
            spread = self._localiser.uncertainty.position_m
            fix = self._walls.correction(
                pose, packet.left, packet.right, packet.front,
                driven_m=delta, along_tolerance_m=max(0.3, 2.0 * spread),
            )
            if fix is not None:
                pose = self._localiser.shift(fix.dx, fix.dy, fix.dtheta)
        if self._lost:
            self._lost = False
            self._pilot.replan_soon(now)
            self._tell("telemetry_back", "telemetry is back: resuming", pose)
        new_event = previous is None or packet.event != previous.event
        if new_event and packet.event is Event.OBSTACLE:
            self._fx.commands.append(STOP)  # at once, not at the next nav step: the base has stopped,
            self._on_notices(self._pilot.obstacle(self._ranges, now), now)  # make it stay so
        if new_event and packet.event is Event.HATCH_OPENED:
            self._hatch_open = False
            self._repeats.cancel(Action.UNLOCK, Action.OPEN_SERVO)  # done: the base has relocked
            self._apply(self._mission.hatch_opened(now))
        if previous is None or packet.button != previous.button:
            self._apply(self._mission.tray(bool(packet.button), now))
        if previous is None or packet.battery != previous.battery:
            self._apply(self._mission.battery(packet.battery_pct, now))  # the mission counts in percent

    def _gap_fill(self, packet: Sensed) -> float:
        """Metres to add for packets lost before `packet` that its distance does not cover (seed form).

        The base drives on what it was last told, so a drive's lost packets covered the distance per
        packet of that drive, until the base's watchdog; the localiser counts the fill as a guess. The
        drive is the last the base heard: a STOP sent into the silence is taken as lost with the line.
        """
        if packet.recovered or not self._base_driving:
            return 0.0
        c = self._config
        return min(packet.lost, round(c.base_watchdog_s / c.telemetry_period_s)) * self._cruise_m

    def _on_stall(self, stall: Stall, pose: Pose, now: float) -> Pose:
        """Stop, take back the odometry counted for nothing, tell staff (once a leg), let the guard evade."""
        self._fx.commands.append(STOP)
        held = stall.pose
        pose = self._localiser.shift(held.x - pose.x, held.y - pose.y)
        text = (
            f"the robot seems stuck at ({pose.x:.1f}, {pose.y:.1f}): driven {now - stall.since:.0f} s"
            f" with the odometry counting {stall.claimed_m:.1f} m but no sensor changing; stopped"
        )
        if self._pilot.stalled(now):
            text += ", it will back off and go round"
        if self._stall_told:
            self._tell("stalled", text, pose)
        else:
            self._stall_told = True
            self._alert(text, "stalled")
        return pose

    def _on_request(self, request: Request, now: float) -> None:
        if not isinstance(request, Request):
            self._refuse(f"a request must be a Request value, got {type(request).__name__}", None)
            return
        self._apply(self._mission.request(request, now))  # bad input is refused there, as an Outcome

    def _on_detection(self, detection: Detection, now: float) -> None:
        if self._overdue(now):
            self._sighted_only(detection, now)
            return
        try:
            fix = self._localiser.recalibrate(detection, self._markers, now)
        except (ValueError, AttributeError) as exc:
            self._refuse(f"marker detection refused: {exc}", None)
            return
        self._fx.messages.append(Message("recalibration", _recalibration_data(fix), staff_only=True))
        if fix.kind is RecalKind.UNKNOWN_MARKER:
            return
        pose = self._localiser.pose
        self._fx.messages.append(self._pose_message())
        if fix.correction_m > self._config.goal_reach_m:
            self._pilot.replan_soon(now)
        self._pilot.saw(fix.marker_id, detection.range_m, pose, now)

    def _overdue(self, now: float) -> bool:
        """Whether a telemetry packet is overdue: lost, its distance not yet in the estimate."""
        heard = self._heard_at
        return heard is not None and now - heard > _OVERDUE_PERIODS * self._config.telemetry_period_s

    def _sighted_only(self, detection: Detection, now: float) -> None:
        """A sighting while packets are lost: it counts for the arrival, but does not move the pose.

        The estimate lacks the distance the lost packets carry (the odometer brings it with the next
        good one, or the seed form's gap fill): a fix now would pull the estimate to where the robot
        is, and that distance would then be added on top, putting the estimate ahead by it at every
        fix made in a gap - and teaching the odometry scale that the base over-reports.
        """
        try:
            check_detection(detection)
        except (ValueError, AttributeError) as exc:
            self._refuse(f"marker detection refused: {exc}", None)
            return
        if detection.marker_id in self._markers:
            self._pilot.saw(detection.marker_id, detection.range_m, self._localiser.pose, now)

    def _check_link(self, now: float) -> None:
        assert self._started_at is not None
        heard = self._started_at if self._heard_at is None else self._heard_at
        if self._lost or now - heard < self._config.telemetry_loss_s:
            return
        self._lost = True
        text = f"no valid telemetry from the base for {now - heard:.1f} s: no motion until it is back"
        self._alert(text, "telemetry_lost")

    def _track_motion(self, commands: Sequence[Command]) -> None:
        """Follow what the base is carrying out, which it ends on its own, brain or no brain."""
        theta, heard = self._localiser.pose.theta, not self._overdue(self._now)
        for command in commands:
            if command.action not in _MOTIONS:
                continue  # HEARTBEAT, the LCD, the hatch: the base carries on
            way = _PIVOTS.get(command.action)
            driving = command.action is Action.FWD
            self._save_now |= way is not None or (driving and not self._driving)
            self._driving = driving
            if heard:  # sent while telemetry is lost, it is likely lost too (a cut line loses both ways)
                self._base_driving = driving
            self._pivot_to = None
            if way is not None:
                self._pivot_to = (wrap_angle(theta + way * math.radians(command.arg)), way)
        if self._pivot_to is not None:
            heading, way = self._pivot_to
            rest = wrap_angle(heading - theta)
            if abs(rest) < math.pi / 2 and way * rest <= 0.0:  # turned as far (or further: the wheels' lag)
                self._pivot_to = None

    def _save_pose(self, now: float) -> None:
        """A "pose" record at most every `pose_save_s` while the estimate changes, at once on a state change.

        The pose saved is where the base leaves the robot if no command follows (saved at once when a
        pivot or a drive starts): a brain that hangs or dies leaves the base to finish a pivot and to
        drive on until its watchdog, and a successor starting from the pose of before would be off by
        all of it (90° at the kitchen's first pivot, a metre along a corridor).
        """
        pose, state = self._left_at(), self._mission.state
        if self._saved is not None and not self._save_now:
            last, last_state = self._saved
            turned = abs(wrap_angle(pose.theta - last.theta))
            moved = pose.distance_to(last) >= _SAVE_MOVED_M or turned >= _SAVE_TURNED
            if state == last_state and (now < self._next_save or not moved):
                return
        self._saved = (pose, state)
        self._save_now = False
        self._next_save = now + self._config.pose_save_s
        saved = replace(self._localiser.saved(), pose=pose)
        self._fx.records.append(Record("pose", saved.as_data(), now))

    def _left_at(self) -> Pose:
        """Where the base leaves the robot on its own: a pivot at its end, a drive at its watchdog or before
        what is ahead (the odometry per packet, in the base's own time, the same whatever the clocks)."""
        pose, c = self._localiser.pose, self._config
        if self._pivot_to is not None:
            return Pose(pose.x, pose.y, self._pivot_to[0])
        if not self._driving:
            return pose
        reach = max(0.0, self._coast_m(c.base_watchdog_s) - self._localiser.coasted_m)
        return Pose(pose.x + reach * math.cos(pose.theta), pose.y + reach * math.sin(pose.theta), pose.theta)

    def _coast_m(self, seconds: float) -> float:
        """Metres a drive goes on by itself in `seconds` without a command: the odometry per packet times
        the packets (the base's own clock), until the base's watchdog, never past the front reading
        less `obstacle_m`."""
        c = self._config
        packets = min(seconds, c.base_watchdog_s) / c.telemetry_period_s
        return max(0.0, min(self._cruise_m * packets, self._ranges.front - c.obstacle_m))

    # -- navigation ----------------------------------------------------------------------------------

    def _nav_step(self, now: float) -> None:
        if self._lost:
            self._fx.commands.append(STOP if self._pilot.moving else HEARTBEAT)
            return
        step = self._pilot.step(self._localiser.pose, self._ranges, now, placed=self._localiser.confirmed)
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
                self._tell(str(notice.event), notice.detail, self._localiser.pose)

    # -- outputs -------------------------------------------------------------------------------------

    def _alert(self, text: str, kind: str = "brain") -> None:
        """Tell staff at once and keep it in the audit trail."""
        order = self._mission.current_order
        order_id = order.id if order else None
        data = {"msg": text, "kind": kind, "order_id": order_id}
        self._fx.messages.append(Message("alert", data, staff_only=True))
        self._audit_seq += 1
        audit = {
            "id": f"brain-{self._run}-{self._audit_seq}",
            "event": str(AuditEvent.ALERT),
            "order_id": order_id,
            "actor": SYSTEM.name,
            "role": str(SYSTEM.role),
            "detail": text,
        }
        self._fx.records.append(Record("audit", audit, self._now))

    def _tell(self, kind: str, text: str, pose: Pose) -> None:
        data = {"kind": kind, "msg": text, "x": pose.x, "y": pose.y, "angle": math.degrees(pose.theta)}
        self._fx.messages.append(Message("nav_event", data, staff_only=True))

    def _refuse(self, text: str, actor: Actor | None) -> None:
        self._fx.errors.append(text)
        room = actor.room if actor is not None and actor.role is Role.PATIENT else None
        self._fx.messages.append(Message("error", {"msg": text}, room=room, staff_only=room is None))

    def _pose_message(self) -> Message:
        pose = self._localiser.pose
        order = self._mission.current_order
        data = {
            "x": pose.x,
            "y": pose.y,
            "angle": math.degrees(pose.theta),
            "uncertainty_m": self._localiser.uncertainty.position_m,
            "moving": self._pilot.moving,
        }
        return Message("robot_pos", data, room=order.room if order else None)

    def _track_hatch(self, commands: Sequence[Command]) -> None:
        for command in commands:
            if command.action is Action.OPEN_SERVO:
                self._hatch_open = True
            elif command.action is Action.CLOSE_SERVO:
                self._hatch_open = False

    # -- the status snapshot -------------------------------------------------------------------------

    @property
    def telemetry_implausible(self) -> int:
        """Telemetry packets the wire's edge dropped as moving or turning more than the robot can."""
        return self._edge.implausible

    def snapshot(self) -> dict[str, Any]:
        """The whole state for `/status` and dashboards, JSON-able (codes never included)."""
        pose = self._localiser.pose
        packet = self._telemetry
        status = self._mission.status()
        order = status["order"]
        path = self._pilot.path
        remaining = self._pilot.remaining_m
        stats = self._edge.stats
        heard = None if self._heard_at is None else self._now - self._heard_at
        return {
            "state": status["state"],
            "x": pose.x,
            "y": pose.y,
            "angle": math.degrees(pose.theta),
            "sensors": packet.ranges_cm if packet else dict.fromkeys(("left", "right", "front", "back")),
            "button": int(packet.button) if packet else None,
            "battery": packet.battery_pct if packet else None,
            "hatch": "open" if self._hatch_open else "locked",
            "order": order,
            "room": order["room"] if order else None,
            "destination": status["destination"],
            "eta_s": None if remaining is None else remaining / self._config.eta_speed_mps,
            "queue": status["queue"],
            "keypad_locked": status["keypad_locked"],
            "path": [[x, y] for x, y in path],
            "uncertainty_m": self._localiser.uncertainty.position_m,
            "uncertainty": self._localiser.uncertainty.as_dict(),
            "pilot": {
                "phase": self._pilot.phase.value,
                "guard": self._pilot.guard_phase.value,
                "marker": self._pilot.marker,
            },
            "telemetry": {
                "ok": not self._lost and packet is not None,
                "age_s": heard,
                "packets": stats.packets,
                "crc_failures": stats.crc_failures,
                "dropped_bytes": stats.dropped_bytes,
            },
            "alerts": list(self._alerts),
        }


def _recalibration_data(fix: Recalibration) -> dict[str, Any]:
    data = fix.as_dict()
    if fix.kind is RecalKind.UNKNOWN_MARKER:
        data["msg"] = f"marker {fix.marker_id} is not in this site's registry: the pose is unchanged"
    return data


def _mission_config(site: Site) -> MissionConfig:
    """The site's [mission] settings with its kitchen and home markers (the kitchen first if it is home)."""
    homes = sorted(site.home_markers, key=lambda m: (m != site.kitchen_marker, m))
    places = {"kitchen_marker": site.kitchen_marker, "home_markers": tuple(homes)}
    return MissionConfig.from_settings(places | dict(site.mission_settings))
