"""The base's two wheels: signed PWM ramped toward the motion's targets at the firmware's pace, and what
each motor driver is told (firmware/base/core/base.cpp's ramp, step for step).

    wheels = WheelRamp(period_us=12_000, step_pwm=10)
    wheels.follow(now_us, 180, 175)        # targets of this tick; ramp steps due by now_us are taken
    wheels.halt()                          # emergency stop: both at 0 at once, no ramp
    left, right = wheels.drives()          # the WheelDrive of each, the same objects while unchanged

A ramp step moves each wheel `step_pwm` toward its target, a wheel changing direction passing
through 0 first; steps are due every `period_us`, the first at once when the wheels were at rest
on their targets. `drives` hands out one WheelDrive per (PWM, direction wanted) and keeps the pair
while nothing it depends on changed, so a tick allocates nothing for the wheels.
"""

from __future__ import annotations

from rdbot.base.hal import WheelDrive


def ramp_step(current: int, target: int, step: int) -> int:
    """One ramp step of a wheel's signed PWM; a wheel changing direction passes through 0 first."""
    goal = 0 if current and (target == 0 or (current > 0) != (target > 0)) else target
    if goal > current:
        return min(current + step, goal)
    return max(current - step, goal)


class WheelRamp:
    """Both wheels' ramped signed PWM (`left`, `right`, negative backwards) and this tick's targets."""

    __slots__ = ("left", "right", "left_target", "right_target", "_period_us", "_step", "_next_step_us",
                 "_ramping", "_known", "_pair", "_made")

    def __init__(self, period_us: int, step_pwm: int) -> None:
        self.left = self.right = 0
        self.left_target = self.right_target = 0
        self._period_us, self._step = period_us, step_pwm
        self._next_step_us: int | None = None  # when the next ramp step is due (None: whenever)
        self._ramping = False
        self._made: dict[tuple[int, int], WheelDrive] = {}
        self._known = [0, 0, 0, 0]  # left, its target, right, its target when `_pair` was made
        self._pair = self._drive(0, 0), self._drive(0, 0)

    @property
    def next_step_us(self) -> int | None:
        """When the next ramp step is due while the wheels ramp toward their targets (None: not ramping)."""
        return self._next_step_us if self._ramping else None

    def halt(self) -> None:
        """Both wheels to 0 at once, no ramp."""
        self.left = self.right = 0
        self._ramping = False

    def follow(self, now_us: int, left_target: int, right_target: int) -> None:
        """Aim at these targets from now; take every ramp step due by `now_us` (whole µs)."""
        self.left_target, self.right_target = left_target, right_target
        left, right = self.left, self.right
        if left == left_target and right == right_target:
            self._ramping = False
            return
        due = self._next_step_us
        if due is None or (not self._ramping and due < now_us):
            due = now_us
        step, period = self._step, self._period_us
        while due <= now_us and (left != left_target or right != right_target):
            left = ramp_step(left, left_target, step)
            right = ramp_step(right, right_target, step)
            due += period
        self.left, self.right = left, right
        self._next_step_us = due
        self._ramping = left != left_target or right != right_target

    def _drive(self, current: int, target: int) -> WheelDrive:
        key = (current, (target > 0) - (target < 0))
        drive = self._made.get(key)
        if drive is None:
            drive = self._made[key] = WheelDrive(abs(current), current > 0 or (current == 0 and target >= 0),
                                                 current == 0 and target == 0)
        return drive

    def drives(self) -> tuple[WheelDrive, WheelDrive]:
        """What the left and right motor drivers are told now (the same pair while nothing changed).

        A turning wheel's drive depends on its PWM alone; a wheel at 0 on its target too."""
        left, right, known = self.left, self.right, self._known
        if (left != known[0] or right != known[2] or (not left and self.left_target != known[1])
                or (not right and self.right_target != known[3])):
            known[:] = left, self.left_target, right, self.right_target
            self._pair = self._drive(left, self.left_target), self._drive(right, self.right_target)
        return self._pair
