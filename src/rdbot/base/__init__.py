"""The base (Arduino role): its controller, the hardware interfaces it talks through, and its pinout."""

from rdbot.base.centering import CenteringRule, WallCentering, centering_rule
from rdbot.base.config import BaseConfig
from rdbot.base.controller import LCD_MESSAGES, BaseController, BaseMode, BaseStats
from rdbot.base.hal import (
    BatteryGauge,
    Controller,
    Hardware,
    HatchServo,
    Imu,
    Lcd,
    Motors,
    Outputs,
    PayloadButton,
    Readings,
    Ultrasonics,
    WheelDrive,
    apply_outputs,
    read_sensors,
    run_once,
)
from rdbot.base.pins import Pinout
from rdbot.protocol import NO_ECHO_CM  # the wire's constant, also what the base's drivers report

__all__ = [
    "NO_ECHO_CM",
    "LCD_MESSAGES",
    "BaseConfig",
    "BaseController",
    "BaseMode",
    "BaseStats",
    "CenteringRule",
    "WallCentering",
    "centering_rule",
    "BatteryGauge",
    "Controller",
    "Hardware",
    "HatchServo",
    "Imu",
    "Lcd",
    "Motors",
    "Outputs",
    "PayloadButton",
    "Pinout",
    "Readings",
    "Ultrasonics",
    "WheelDrive",
    "apply_outputs",
    "read_sensors",
    "run_once",
]
