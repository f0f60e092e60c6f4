"""Missions (SPEC §4), sans-I/O: the state machine, the order queue, delivery codes and the keypad."""

from rdbot.mission.config import MissionConfig
from rdbot.mission.keypad import draw_code
from rdbot.mission.machine import MissionMachine
from rdbot.mission.model import MOVING_STATES, AuditEvent, MissionState, Order, OrderStatus, SavedMission
from rdbot.mission.outcome import NOTHING, Outcome
from rdbot.vocab import KEYS
from rdbot.vocab import keypad_key as parse_key

__all__ = [
    "KEYS",
    "MOVING_STATES",
    "NOTHING",
    "AuditEvent",
    "MissionConfig",
    "MissionMachine",
    "MissionState",
    "Order",
    "OrderStatus",
    "Outcome",
    "SavedMission",
    "draw_code",
    "parse_key",
]
