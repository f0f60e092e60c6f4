"""The base controller (Arduino role, SPEC §2), sans-I/O: bytes, readings and time in; wheels, servo, LCD out.

One `tick` does, in order: integrate the gyro (or calibrate it) and the odometry estimate over the
interval just elapsed, clear obstacle holds whose sensor now reads clear, act on the commands
received, run the safety checks (front and back obstacle, watchdog, pivot reached, tray taken),
steer and ramp the wheels, and emit telemetry when its 50 ms period is due.

Decisions where SPEC §2 leaves room:
- A front obstacle (< 20 cm) while going forward stops at once and reports event 1; FWD is refused
  until the front reads clear, and the base never resumes on its own: it waits for the next motion
  command. The same holds behind while reversing (< 15 cm), also reported as event 1. Pivots and
  the other direction stay allowed, so the brain can evade.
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
- Calibration takes one gyro sample per tick; motion commands are refused until it is done.
- Every emergency stop for an obstacle shows LCD message 6, "Obstacle !".
- At most `EVENT_QUEUE` events wait to be sent (the firmware's static memory); a ninth drops the oldest.

It computes as the firmware does (firmware/base/core/base.cpp), in integers (`rdbot.base.fixed`):
the yaw, the odometry and the centering law; the time is taken in whole microseconds.
"""

from __future__ import annotations

import enum
from collections import deque
from dataclasses import dataclass

from rdbot.base.centering import CenteringRule, WallCentering
from rdbot.base.config import BaseConfig
from rdbot.base.fixed import Fixed
from rdbot.base.hal import LCD_WIDTH, Outputs, Readings, WheelDrive
from rdbot.protocol import (
    BATTERY_UNKNOWN,
    LCD_MAX_STARS,
    ODOMETER_MODULUS,
    Action,
    Command,
    Decoder,
    DecoderStats,
    Event,
    Form,
    LcdMessage,
)
from rdbot.protocol.packets import telemetry_bytes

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
EVENT_QUEUE = 8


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


def _ramp_step(current: int, target: int, step: int) -> int:
    """One ramp step of a wheel's signed PWM; a wheel changing direction passes through 0 first."""
    goal = 0 if current and (target == 0 or (current > 0) != (target > 0)) else target
    if goal > current:
        return min(current + step, goal)
    return max(current - step, goal)


def _lcd_line(text: str) -> str:
    return text[:LCD_WIDTH].ljust(LCD_WIDTH)


def _int16(value: int) -> int:
    return ((value + 32768) & 0xFFFF) - 32768


class BaseController:
    """The Arduino's firmware logic: call `tick` every loop with the time, the bytes and the sensors."""

    def __init__(self, config: BaseConfig | None = None) -> None:
        self._cfg = cfg = config or BaseConfig()
        self._decoder = Decoder(Command)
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
        self._t0_us: int | None = None  # the first tick's time, whole µs
        self._t_last = 0.0
        self._t_last_us = 0
        self._telemetry_index = -1
        self._last_packet_us = 0
        self._watchdog_tripped = False
        self._motion = BaseMode.STOPPED
        self._speed = 0  # PWM of the current motion command
        self._pivot_goal: int | None = None  # yaw (Fixed.yaw_degree units) at which the pivot stops
        self._left = 0  # ramped signed PWM actually commanded, per wheel
        self._right = 0
        self._ramping = False
        self._next_step_us: int | None = None  # when the next ramp step is due (None: whenever)
        self._front_hold = False
        self._back_hold = False
        self._delivery = False
        self._hatch_open = False
        self._servo_deg = cfg.servo_locked_deg
        self._lcd = (_lcd_line("Robot pret"), _lcd_line("En attente..."))
        self._samples = 0
        self._sample_sum = 0
        self._yaw = 0  # Fixed.yaw_degree units, clockwise > 0
        self._turn = 0  # the gyro's rate past its dead band, Fixed.gyro_dps units, clockwise > 0
        self._odometry = 0  # estimated distance not yet reported, Fixed.odometry_cm units
        self._odometer = 0  # the running sum of reported cm, modulo 256 (the checked telemetry's byte 9)
        self._checked = False  # the last valid command was checked: answer in the checked form
        self._events: deque[list] = deque(maxlen=EVENT_QUEUE)  # [event, packets left to carry it]
        self._counts = dict.fromkeys(("commands", "refused", "bad_arguments", "obstacle_stops",
                                      "watchdog_trips"), 0)
        self._left_target = self._right_target = 0
        self._drives: dict[tuple[int, int], WheelDrive] = {}
        self._outputs: Outputs | None = None
        self._output_state: tuple[object, ...] = ()  # what `_outputs` was made from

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
        if self._motion is BaseMode.STOPPED and (self._front_hold or self._back_hold):
            return BaseMode.OBSTACLE_STOP
        return self._motion

    @property
    def calibrated(self) -> bool:
        """Whether the gyro bias is known (motion is refused until it is)."""
        return self._samples >= self._cfg.calibration_samples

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
        return self._left, self._right

    @property
    def stats(self) -> BaseStats:
        """Command and safety counters since start."""
        return BaseStats(**self._counts)

    @property
    def protocol_stats(self) -> DecoderStats:
        """The command decoder's counters: packets, dropped bytes, unknown actions."""
        return self._decoder.stats

    # -- the loop ----------------------------------------------------------------------------------

    def tick(self, now: float, received: bytes, readings: Readings) -> Outputs:
        """Advance to `now` (seconds, monotonic) with the bytes received since the last tick and a sensor
        sample; returns what to send and how to drive the actuators until the next tick."""
        cfg = self._cfg
        now_us = round(now * 1_000_000)  # every comparison of times is exact, in whole µs
        if self._t0_us is None:
            self._t_last = now
            self._t0_us = self._t_last_us = self._last_packet_us = now_us
        if now < self._t_last:
            raise ValueError(f"tick time went backwards: {now} s after {self._t_last} s; pass monotonic time")
        self._t_last = now
        self._integrate(now_us - self._t_last_us, readings.gyro_z_raw)
        self._t_last_us = now_us

        maximum = cfg.sensor_max_cm
        front, back = readings.front_cm, readings.back_cm
        front = front if front < maximum else maximum
        back = back if back < maximum else maximum
        if self._front_hold and front >= cfg.front_stop_cm:
            self._front_hold = False
        if self._back_hold and back >= cfg.back_stop_cm:
            self._back_hold = False

        if received:
            commands = self._decoder.feed(received)
            if commands:
                self._last_packet_us = now_us
                self._watchdog_tripped = False
                self._checked = self._decoder.last_form is Form.CHECKED
                for command in commands:
                    self._handlers[command.action](command)

        self._safety(now_us, front, back, readings.button)
        self._drive_wheels(now_us, readings)
        index = (now_us - self._t0_us) // self._fx.telemetry_period_us
        if index > self._telemetry_index:
            self._telemetry_index = index
            return self._output(self._telemetry(readings, front, back))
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
        fx = self._fx
        due = self._t0_us + (self._telemetry_index + 1) * fx.telemetry_period_us
        if self._ramping and self._next_step_us is not None:
            due = min(due, self._next_step_us)
        if not self._watchdog_tripped:
            due = min(due, self._last_packet_us + fx.watchdog_us)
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
        elif not self._motion_allowed() or (self._front_hold if forward else self._back_hold):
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
        self._left = self._right = 0
        self._ramping = False

    def _event(self, event: Event) -> None:
        self._events.append([event, self._cfg.event_repeats])

    def _integrate(self, dt_us: int, gyro_raw: int) -> None:
        samples = self._cfg.calibration_samples
        if self._samples < samples:
            self._samples += 1
            self._sample_sum += gyro_raw
        else:  # the rate against the bias, both times the sample count: no division
            rate = gyro_raw * samples - self._sample_sum
            self._turn = rate if abs(rate) >= self._fx.gyro_dead_band else 0
            self._yaw += self._turn * dt_us
        left, right = self._left, self._right
        if left or right:  # the robot moves at the mean of its wheels' speeds
            table = self._fx.wheel_um_s
            self._odometry += (table[left + 255] + table[right + 255]) * dt_us

    def _safety(self, now_us: int, front: int, back: int, button: bool) -> None:
        cfg = self._cfg
        motion = self._motion
        if motion is BaseMode.FORWARD and front < cfg.front_stop_cm:
            self._front_hold = True
            self._obstacle_stop()
        elif motion is BaseMode.BACKWARD and back < cfg.back_stop_cm:
            self._back_hold = True
            self._obstacle_stop()
        if not self._watchdog_tripped and now_us - self._last_packet_us >= self._fx.watchdog_us:
            self._watchdog_tripped = True
            self._counts["watchdog_trips"] += 1
            self._halt()
        goal = self._pivot_goal
        if goal is not None and (self._yaw >= goal if motion is BaseMode.PIVOT_RIGHT else self._yaw <= goal):
            self._halt()
        if self._delivery and self._hatch_open and not button:
            self._delivery = False
            self._hatch_open = False
            self._servo_deg = cfg.servo_locked_deg
            self._show(*LCD_MESSAGES[LcdMessage.ENJOY])
            self._event(Event.HATCH_OPENED)

    def _obstacle_stop(self) -> None:
        self._halt()
        self._counts["obstacle_stops"] += 1
        self._show(*LCD_MESSAGES[LcdMessage.OBSTACLE])
        self._event(Event.OBSTACLE)

    def _targets(self, now_us: int, readings: Readings) -> tuple[int, int]:
        motion, speed = self._motion, self._speed
        if motion is BaseMode.FORWARD:
            maximum = self._cfg.sensor_max_cm
            steer = self._centering.update(now_us, min(readings.left_cm, maximum),
                                           min(readings.right_cm, maximum), self._turn, speed)
            return (speed - steer, speed) if steer > 0 else (speed, speed + steer)
        if motion is BaseMode.BACKWARD:
            return -speed, -speed
        if motion is BaseMode.PIVOT_LEFT:
            return -speed, speed
        if motion is BaseMode.PIVOT_RIGHT:
            return speed, -speed
        return 0, 0

    def _drive_wheels(self, now_us: int, readings: Readings) -> None:
        left_target, right_target = self._targets(now_us, readings)
        self._left_target, self._right_target = left_target, right_target
        if self._left == left_target and self._right == right_target:
            self._ramping = False
            return
        period, step = self._fx.ramp_period_us, self._cfg.ramp_step_pwm
        due = self._next_step_us
        if due is None or (not self._ramping and due < now_us):
            due = now_us
        while due <= now_us and (self._left != left_target or self._right != right_target):
            self._left = _ramp_step(self._left, left_target, step)
            self._right = _ramp_step(self._right, right_target, step)
            due += period
        self._next_step_us = due
        self._ramping = self._left != left_target or self._right != right_target

    def _telemetry(self, readings: Readings, front: int, back: int) -> bytes:
        event = Event.NONE
        if self._events:
            pending = self._events[0]
            event = pending[0]
            pending[1] -= 1
            if not pending[1]:
                self._events.popleft()
        unit = self._fx.odometry_cm
        whole = abs(self._odometry) // unit  # toward zero: the remainder waits for the next packet
        delta = max(-128, min(127, whole if self._odometry >= 0 else -whole))
        self._odometry -= delta * unit
        self._odometer = (self._odometer + delta) % ODOMETER_MODULUS
        maximum = self._cfg.sensor_max_cm
        battery = readings.battery_pct
        return telemetry_bytes(
            min(readings.left_cm, maximum), min(readings.right_cm, maximum), front, back,
            _int16((2 * self._yaw + self._fx.yaw_degree) // (2 * self._fx.yaw_degree)),
            int(readings.button), event, self._odometer if self._checked else delta,
            BATTERY_UNKNOWN if battery is None else battery, checked=self._checked,
        )

    def _drive(self, current: int, target: int) -> WheelDrive:
        key = (current, (target > 0) - (target < 0))
        drive = self._drives.get(key)
        if drive is None:
            drive = WheelDrive(abs(current), current > 0 or (current == 0 and target >= 0),
                               current == 0 and target == 0)
            self._drives[key] = drive
        return drive

    def _output(self, tx: bytes) -> Outputs:
        previous = self._outputs
        state = (self._left, self._left_target, self._right, self._right_target, self._servo_deg, self._lcd)
        if not tx and previous is not None and not previous.tx and state == self._output_state:
            return previous  # the same wheels, servo and LCD as the previous tick, nothing to send
        self._output_state = state
        left = self._drive(self._left, self._left_target)
        right = self._drive(self._right, self._right_target)
        if (not tx and previous is not None and not previous.tx and previous.left is left
                and previous.right is right and previous.servo_deg == self._servo_deg
                and previous.lcd == self._lcd):
            return previous
        self._outputs = Outputs(tx, left, right, self._servo_deg, self._lcd)
        return self._outputs
