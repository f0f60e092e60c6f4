"""The base controller (Arduino role, SPEC §2), sans-I/O: bytes, readings and time in; wheels, servo, LCD out.

One `tick` does, in order: integrate the gyro (or calibrate it) and the odometry estimate over the
interval just elapsed, clear obstacle holds whose sensor now reads clear, act on the commands
received, run the safety checks (front, back and side obstacle, watchdog, pivot reached, tray taken),
steer and ramp the wheels, and emit telemetry when its 50 ms period is due.

Decisions where SPEC §2 leaves room:
- A front obstacle (< 20 cm) while going forward stops at once and reports event 1; FWD is refused
  until the front reads clear, and the base never resumes on its own: it waits for the next motion
  command. The same holds behind while reversing (< 15 cm), also reported as event 1. Pivots and
  the other direction stay allowed, so the brain can evade.
- A side ranger under `side_stop_cm` (6 cm) while driving either way stops the same way (event 1):
  the front and back cones (15°) do not see a wall met at a shallow angle, and near a wall the
  centering's turn away swings the body into it. FWD and BACK are refused until both sides read
  clear; pivots stay allowed (the round body turns in place without touching), so the brain turns
  away. A wall corner between the cones (a door jamb) stays unseen by any ranger.
- Wall centering (FWD only) is `rdbot.base.centering`: SPEC §2's rules choosing between steering
  away from a close wall, going straight (along the remaining wall, or on the gyro's heading), and a
  PID on L-R toward the larger side, the inner wheel never below 130 at cruise.
- Delivery mode (UNLOCK) ends when the tray is taken (event 2) or on CLOSE_SERVO (a cancelled
  delivery); motion commands are refused while it lasts. OPEN_SERVO is refused outside it: the
  command packet has no checksum, and a garbled STOP (5 -> 7) must never open the hatch in transit.
  A repeated UNLOCK (the brain re-sends it at the door) changes nothing.
- The watchdog trips once per silence; any valid packet (HEARTBEAT included) re-arms it; a checked
  command whose CRC fails is dropped and counted and re-arms nothing.
- Telemetry goes out in the form of the last valid command (docs/wire.md): 0xBC with the running
  odometer after a checked (0xAC) command, else 0xBB with the per-packet delta (0xBB before any).
- The checked-form latch: once a valid 0xAC command has been heard, the seed form (0xAA) is refused
  until the base restarts (a fresh controller), so line noise cannot forge a command. A refused one
  is dropped and counted (`protocol_stats.seed_refused`), feeds no watchdog and leaves the telemetry
  form alone. A base that only ever hears 0xAA (a `wire = "seed"` brain) obeys it as before.
- Calibration takes one gyro sample per tick; motion commands are refused until it is done.
- Every emergency stop for an obstacle shows LCD message 6, "Obstacle !".
- At most `EVENT_QUEUE` events wait to be sent (the firmware's static memory); a ninth drops the oldest
  (`rdbot.base.report`, which also keeps the distance not yet reported and makes the packet).

It computes as the firmware does (firmware/base/core/base.cpp), in integers (`rdbot.base.fixed`):
the yaw, the odometry and the centering law; the time is taken in whole microseconds.
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

from rdbot.base.centering import CenteringRule, WallCentering
from rdbot.base.config import BaseConfig
from rdbot.base.fixed import Fixed
from rdbot.base.hal import LCD_WIDTH, Outputs, Readings
from rdbot.base.report import Report
from rdbot.base.wheels import WheelRamp
from rdbot.protocol import (
    LCD_MAX_STARS,
    Action,
    Command,
    Decoder,
    DecoderStats,
    Event,
    Form,
    LcdMessage,
)

_NO_TX = b""

LCD_MESSAGES: dict[int, tuple[str, str]] = {  # the texts of the wire's LCD_MSG ids (LcdMessage)
    LcdMessage.CODE_OK: ("Code OK!", ""),
    LcdMessage.CODE_WRONG: ("Code faux!", ""),
    LcdMessage.ENTER_CODE: ("Entrez le code", ""),
    LcdMessage.READY: ("Robot pret", "En attente..."),
    LcdMessage.ENJOY: ("Bon appetit !", ""),
    LcdMessage.OBSTACLE: ("Obstacle !", ""),
    LcdMessage.BATTERY_LOW: ("Batterie faible", ""),
}
UNLOCK_CODE_MAX = 999_999


class BaseMode(enum.Enum):
    """What the base is doing, as a dashboard would show it."""

    CALIBRATING = "calibrating"
    STOPPED = "stopped"
    FORWARD = "forward"
    BACKWARD = "backward"
    PIVOT_LEFT = "pivot_left"
    PIVOT_RIGHT = "pivot_right"
    OBSTACLE_STOP = "obstacle_stop"
    WATCHDOG_STOP = "watchdog_stop"
    DELIVERY = "delivery"


_MOTIONS = (BaseMode.FORWARD, BaseMode.BACKWARD, BaseMode.PIVOT_LEFT, BaseMode.PIVOT_RIGHT)


@dataclass(frozen=True, slots=True)
class BaseStats:
    """Counters since start: commands acted on, refused (motion locked) or with a bad argument; stops."""

    commands: int = 0
    refused: int = 0
    bad_arguments: int = 0
    obstacle_stops: int = 0
    watchdog_trips: int = 0


def _lcd_line(text: str) -> str:
    return text[:LCD_WIDTH].ljust(LCD_WIDTH)


class BaseController:
    """The Arduino's firmware logic: call `tick` every loop with the time, the bytes and the sensors."""

    def __init__(self, config: BaseConfig | None = None) -> None:
        self._cfg = cfg = config or BaseConfig()
        self._decoder = Decoder(Command, latch=True)
        self._handlers = {
            Action.HEARTBEAT: self._on_heartbeat,
            Action.FWD: self._on_drive,
            Action.BACK: self._on_drive,
            Action.LEFT: self._on_pivot,
            Action.RIGHT: self._on_pivot,
            Action.STOP: self._on_stop,
            Action.UNLOCK: self._on_unlock,
            Action.OPEN_SERVO: self._on_servo,
            Action.CLOSE_SERVO: self._on_servo,
            Action.LCD_MSG: self._on_lcd,
        }
        self._fx = fx = Fixed.of(cfg)
        self._centering = WallCentering(cfg, fx)
        # the figures every tick reads, as plain attributes
        self._needed = cfg.calibration_samples
        self._dead_band, self._wheel_um_s = fx.gyro_dead_band, fx.wheel_um_s
        self._maximum, self._front_stop = cfg.sensor_max_cm, cfg.front_stop_cm
        self._back_stop, self._side_stop = cfg.back_stop_cm, cfg.side_stop_cm
        self._watchdog_us, self._period_us = fx.watchdog_us, fx.telemetry_period_us
        self._t0_us: int | None = None  # the first tick's time, whole µs
        self._t_last = 0.0
        self._t_last_us = 0
        self._next_telemetry_us = 0  # when the next telemetry packet is due, whole µs
        self._last_packet_us = 0
        self._watchdog_tripped = False
        self._motion = BaseMode.STOPPED
        self._speed = 0  # PWM of the current motion command
        self._pivot_goal: int | None = None  # yaw (Fixed.yaw_degree units) at which the pivot stops
        self._wheels = WheelRamp(fx.ramp_period_us, cfg.ramp_step_pwm)
        self._front_hold = False
        self._back_hold = False
        self._side_hold = False
        self._delivery = False
        self._hatch_open = False
        self._servo_deg = cfg.servo_locked_deg
        self._lcd = (_lcd_line("Robot pret"), _lcd_line("En attente..."))
        self._samples = 0
        self._sample_sum = 0
        self._yaw = 0  # Fixed.yaw_degree units, clockwise > 0
        self._turn = 0  # the gyro's rate past its dead band, Fixed.gyro_dps units, clockwise > 0
        self._report = Report(cfg.event_repeats, fx.odometry_cm, fx.yaw_degree, cfg.sensor_max_cm)
        self._counts = dict.fromkeys(("commands", "refused", "bad_arguments", "obstacle_stops",
                                      "watchdog_trips"), 0)
        self._outputs: Outputs | None = None

    # -- read-only state ---------------------------------------------------------------------------

    @property
    def config(self) -> BaseConfig:
        """The figures this controller runs with."""
        return self._cfg

    @property
    def mode(self) -> BaseMode:
        """What the base is doing now."""
        if self._samples < self._cfg.calibration_samples:
            return BaseMode.CALIBRATING
        if self._delivery:
            return BaseMode.DELIVERY
        if self._watchdog_tripped:
            return BaseMode.WATCHDOG_STOP
        if self._motion is BaseMode.STOPPED and (self._front_hold or self._back_hold or self._side_hold):
            return BaseMode.OBSTACLE_STOP
        return self._motion

    @property
    def calibrated(self) -> bool:
        """Whether the gyro bias is known (motion is refused until it is)."""
        return self._samples >= self._needed

    @property
    def gyro_bias_raw(self) -> float:
        """The gyro Z bias measured at start-up, raw units (0 until calibrated)."""
        return self._sample_sum / self._samples if self.calibrated else 0.0

    @property
    def yaw_deg(self) -> float:
        """Integrated yaw since start, degrees, positive clockwise seen from above (not wrapped)."""
        return self._yaw / self._fx.yaw_degree

    @property
    def centering_rule(self) -> CenteringRule:
        """The wall-centering rule of the last update (meaningful while going forward)."""
        return self._centering.rule

    @property
    def wheels_pwm(self) -> tuple[int, int]:
        """The ramped signed PWM of the left and right wheels (negative backwards)."""
        return self._wheels.left, self._wheels.right

    @property
    def stats(self) -> BaseStats:
        """Command and safety counters since start."""
        return BaseStats(**self._counts)

    @property
    def protocol_stats(self) -> DecoderStats:
        """The command decoder's counters: packets, dropped bytes, unknown actions, seed refused."""
        return self._decoder.stats

    # -- the loop ----------------------------------------------------------------------------------

    def tick(
        self, now: float, received: bytes, readings: Readings, gyro_samples: Sequence[Sequence[float]] = (),
    ) -> Outputs:
        """Advance to `now` (seconds, monotonic) with the bytes received since the last tick and a sensor
        sample; returns what to send and how to drive the actuators until the next tick.

        `gyro_samples`, if given, are the gyro's readings since the last tick, oldest first, as
        (end time s, raw), the last ending at `now` (an IMU's FIFO; the event-stepped simulator's
        `World.gyro_samples`): each is integrated over its own time, in place of
        `readings.gyro_z_raw` over the whole interval."""
        now_us = round(now * 1_000_000)  # every comparison of times is exact, in whole µs
        if self._t0_us is None:
            self._t_last = now
            self._t0_us = self._t_last_us = self._last_packet_us = self._next_telemetry_us = now_us
        if now < self._t_last:
            raise ValueError(f"tick time went backwards: {now} s after {self._t_last} s; pass monotonic time")
        self._t_last = now
        if gyro_samples:
            last_us = self._t_last_us
            for end_s, raw in gyro_samples:
                end_us = round(end_s * 1_000_000)
                self._integrate(end_us - last_us, int(raw))
                last_us = end_us
        else:
            self._integrate(now_us - self._t_last_us, readings.gyro_z_raw)
        self._t_last_us = now_us

        maximum = self._maximum
        front, back = readings.front_cm, readings.back_cm
        if front > maximum:
            front = maximum
        if back > maximum:
            back = maximum
        if self._front_hold and front >= self._front_stop:
            self._front_hold = False
        if self._back_hold and back >= self._back_stop:
            self._back_hold = False
        side = min(readings.left_cm, readings.right_cm)
        if self._side_hold and side >= self._side_stop:
            self._side_hold = False

        if received:
            commands = self._decoder.feed(received)
            if commands:
                self._last_packet_us = now_us
                self._watchdog_tripped = False
                self._report.checked = self._decoder.last_form is Form.CHECKED
                for command in commands:
                    self._handlers[command.action](command)

        self._safety(now_us, front, back, side, readings.button)
        self._steer(now_us, readings)
        if now_us >= self._next_telemetry_us:  # the packet of period (now - t0) // period is due
            period = self._period_us
            self._next_telemetry_us = self._t0_us + ((now_us - self._t0_us) // period + 1) * period
            return self._output(self._report.packet(readings, front, back, self._yaw))
        return self._output(_NO_TX)

    def next_tick_s(self, fine_s: float) -> float:
        """The latest time the next tick may come without changing what the base does, if no bytes arrive
        and no sensor changes before: its next ramp step, telemetry packet or watchdog deadline, and
        `fine_s` before its next centering update (whose damping reads the turn rate of the last
        `fine_s`, as a loop ticking every `fine_s` would) then the update; `fine_s` after this tick while
        it calibrates (every sample counts) or pivots toward a goal (it stops on the integrated yaw).
        For event-stepped simulation (`rdbot.run.lockstep`)."""
        if self._t0_us is None or self._pivot_goal is not None or not self.calibrated:
            return self._t_last + fine_s
        due = self._next_telemetry_us
        ramp = self._wheels.next_step_us
        if ramp is not None:
            due = min(due, ramp)
        if not self._watchdog_tripped:
            due = min(due, self._last_packet_us + self._watchdog_us)
        centering = self._centering.next_update_us
        if self._motion is BaseMode.FORWARD and centering is not None:
            before = centering - round(fine_s * 1_000_000)
            due = min(due, before if before > self._t_last_us else centering)
        return due / 1_000_000

    # -- commands ----------------------------------------------------------------------------------

    def _accept(self) -> None:
        self._counts["commands"] += 1

    def _refuse(self) -> None:
        self._counts["refused"] += 1

    def _bad_argument(self) -> None:
        self._counts["bad_arguments"] += 1

    def _motion_allowed(self) -> bool:
        return self.calibrated and not self._delivery

    def _on_heartbeat(self, command: Command) -> None:
        self._accept()

    def _on_drive(self, command: Command) -> None:
        forward = command.action is Action.FWD
        if not 0 <= command.arg <= 255:
            self._bad_argument()
        elif not self._motion_allowed() or self._side_hold or (
                self._front_hold if forward else self._back_hold):
            self._refuse()
        else:
            self._accept()
            motion = BaseMode.FORWARD if forward else BaseMode.BACKWARD
            if motion is not self._motion:
                self._centering.reset()
            self._motion = motion
            self._speed = command.arg or self._cfg.cruise_pwm
            self._pivot_goal = None

    def _on_pivot(self, command: Command) -> None:
        clockwise = command.action is Action.RIGHT
        if not 0 <= command.arg <= self._cfg.max_pivot_deg:
            self._bad_argument()
        elif not self._motion_allowed():
            self._refuse()
        else:
            self._accept()
            self._motion = BaseMode.PIVOT_RIGHT if clockwise else BaseMode.PIVOT_LEFT
            self._speed = self._cfg.pivot_pwm
            angle = command.arg if clockwise else -command.arg
            self._pivot_goal = self._yaw + angle * self._fx.yaw_degree if angle else None

    def _on_stop(self, command: Command) -> None:
        self._accept()
        self._halt()

    def _on_unlock(self, command: Command) -> None:
        if not 0 <= command.arg <= UNLOCK_CODE_MAX:
            self._bad_argument()
            return
        self._accept()
        self._halt()
        if not self._delivery:  # a repeat (the brain re-sends it) leaves the LCD's stars alone
            self._delivery = True
            self._show(*LCD_MESSAGES[LcdMessage.ENTER_CODE])

    def _on_servo(self, command: Command) -> None:
        opening = command.action is Action.OPEN_SERVO
        if not 0 <= command.arg <= 180:
            self._bad_argument()
            return
        if opening and not self._delivery:
            self._refuse()  # the hatch opens only in delivery mode: a garbled packet must not open it
            return
        self._accept()
        if opening:
            self._servo_deg = command.arg or self._cfg.servo_unlocked_deg
        else:
            self._servo_deg = command.arg or self._cfg.servo_locked_deg
            self._delivery = False
        self._hatch_open = opening

    def _on_lcd(self, command: Command) -> None:
        message_id = command.arg
        stars = message_id - LcdMessage.STARS
        if message_id in LCD_MESSAGES:
            self._show(*LCD_MESSAGES[message_id])
        elif 0 <= stars <= LCD_MAX_STARS:
            self._show(LCD_MESSAGES[LcdMessage.ENTER_CODE][0], "Code: " + "*" * stars)
        else:
            self._bad_argument()
            return
        self._accept()

    # -- behaviour ---------------------------------------------------------------------------------

    def _show(self, line1: str, line2: str) -> None:
        self._lcd = (_lcd_line(line1), _lcd_line(line2))

    def _halt(self) -> None:
        """Emergency stop: both wheels to 0 at once, no ramp."""
        self._motion = BaseMode.STOPPED
        self._pivot_goal = None
        self._wheels.halt()

    def _integrate(self, dt_us: int, gyro_raw: int) -> None:
        samples = self._needed
        if self._samples < samples:
            self._samples += 1
            self._sample_sum += gyro_raw
        else:  # the rate against the bias, both times the sample count: no division
            rate = gyro_raw * samples - self._sample_sum
            self._turn = turn = rate if rate >= self._dead_band or -rate >= self._dead_band else 0
            self._yaw += turn * dt_us
        wheels = self._wheels
        left, right = wheels.left, wheels.right
        if left or right:  # the robot moves at the mean of its wheels' speeds
            table = self._wheel_um_s
            self._report.odometry += (table[left + 255] + table[right + 255]) * dt_us

    def _safety(self, now_us: int, front: int, back: int, side: int, button: bool) -> None:
        motion = self._motion
        if motion is BaseMode.FORWARD and front < self._front_stop:
            self._front_hold = True
            self._obstacle_stop()
        elif motion is BaseMode.BACKWARD and back < self._back_stop:
            self._back_hold = True
            self._obstacle_stop()
        elif (motion is BaseMode.FORWARD or motion is BaseMode.BACKWARD) and side < self._side_stop:
            self._side_hold = True
            self._obstacle_stop()
        if not self._watchdog_tripped and now_us - self._last_packet_us >= self._watchdog_us:
            self._watchdog_tripped = True
            self._counts["watchdog_trips"] += 1
            self._halt()
        goal = self._pivot_goal
        if goal is not None and (self._yaw >= goal if motion is BaseMode.PIVOT_RIGHT else self._yaw <= goal):
            self._halt()
        if self._delivery and self._hatch_open and not button:
            self._delivery = False
            self._hatch_open = False
            self._servo_deg = self._cfg.servo_locked_deg
            self._show(*LCD_MESSAGES[LcdMessage.ENJOY])
            self._report.event(Event.HATCH_OPENED)

    def _obstacle_stop(self) -> None:
        self._halt()
        self._counts["obstacle_stops"] += 1
        self._show(*LCD_MESSAGES[LcdMessage.OBSTACLE])
        self._report.event(Event.OBSTACLE)

    def _steer(self, now_us: int, readings: Readings) -> None:
        """Set the wheels' targets for the motion (wall centering going forward) and ramp toward them."""
        motion, speed, wheels = self._motion, self._speed, self._wheels
        if motion is BaseMode.FORWARD:
            maximum = self._maximum
            left, right = readings.left_cm, readings.right_cm
            steer = self._centering.update(now_us, left if left < maximum else maximum,
                                           right if right < maximum else maximum, self._turn, speed)
            if steer > 0:
                wheels.follow(now_us, speed - steer, speed)
            else:
                wheels.follow(now_us, speed, speed + steer)
        elif motion is BaseMode.STOPPED:
            wheels.follow(now_us, 0, 0)
        elif motion is BaseMode.BACKWARD:
            wheels.follow(now_us, -speed, -speed)
        elif motion is BaseMode.PIVOT_LEFT:
            wheels.follow(now_us, -speed, speed)
        else:
            wheels.follow(now_us, speed, -speed)

    def _output(self, tx: bytes) -> Outputs:
        """This tick's outputs: the previous tick's object itself when nothing changed and nothing is sent."""
        left, right = self._wheels.drives()
        previous = self._outputs
        if (not tx and previous is not None and not previous.tx and previous.left is left
                and previous.right is right and previous.servo_deg == self._servo_deg
                and previous.lcd == self._lcd):
            return previous
        self._outputs = Outputs(tx, left, right, self._servo_deg, self._lcd)
        return self._outputs
