"""Mission settings from a site file: SPEC figures by default, clear errors for unknown or bad values."""

from __future__ import annotations

import pytest

from rdbot.chance import Seeded
from rdbot.mission import MissionConfig, MissionMachine
from rdbot.vocab import SYSTEM, Request


def test_the_defaults_are_the_spec_figures():
    c = MissionConfig()
    assert (c.queue_limit, c.code_digits, c.keypad_attempts, c.leg_timeout_s) == (5, 6, 5, 600.0)
    assert (c.battery_critical_pct, c.battery_low_pct, c.battery_charged_pct) == (10, 20, 80)
    assert (c.kitchen_marker, c.home_marker, c.kitchen_is_home) == (29, 29, True)


def test_from_settings_takes_a_site_table():
    c = MissionConfig.from_settings({"queue_limit": 3, "keypad_lockout_s": 60, "home_markers": [29]})
    assert (c.queue_limit, c.keypad_lockout_s, c.home_markers) == (3, 60, (29,))


def test_an_unknown_setting_is_named_with_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown mission setting\(s\) \['queue_size'\]: known settings"):
        MissionConfig.from_settings({"queue_size": 3})


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"queue_limit": -1}, "queue_limit must be a whole number in 0..1000, got -1"),
        ({"code_digits": 7}, "code_digits must be a whole number in 4..6, got 7"),
        ({"leg_timeout_s": 0}, "leg_timeout_s must be a number of seconds in (0, 86400), got 0"),
        ({"leg_timeout_s": "600"}, "got '600'"),
        ({"battery_low_pct": 5}, "battery_critical_pct <= battery_low_pct <= battery_charged_pct"),
        ({"kitchen_marker": 250}, "kitchen_marker must be a whole number in 0..249"),
        ({"home_markers": []}, "home_markers must be a non-empty list of marker ids"),
        ({"keypad_attempts": True}, "keypad_attempts must be a whole number"),
    ],
)
def test_bad_values_say_which_setting_and_what_is_expected(settings, message):
    with pytest.raises(ValueError) as caught:
        MissionConfig.from_settings(settings)
    assert message in str(caught.value)


@pytest.mark.parametrize(
    ("rooms", "message"),
    [
        ({}, "site_rooms must name at least one room"),
        ({"F-024": 300}, "room 'F-024' has marker 300; marker ids are 0..249"),
        ({"F-024": ()}, "each room needs a name and a marker id"),
    ],
)
def test_a_bad_room_table_is_refused(rooms, message):
    with pytest.raises(ValueError, match=message):
        MissionMachine(rooms)


def test_a_code_source_giving_bad_codes_is_a_programming_error():
    machine = MissionMachine({"F-024": 24}, code_source=lambda: "12ab56")
    with pytest.raises(ValueError, match="code_source must return 6 decimal digits, got '12ab56'"):
        machine.request(Request("new_order", SYSTEM, {"order": {"id": "A1", "room": "F-024"}}), 0.0)


def test_codes_and_audit_ids_come_from_the_chance_the_machine_is_given():
    def first_code_and_audit_id(seed):
        machine = MissionMachine({"F-024": 24}, chance=Seeded(seed))
        outcome = machine.request(Request("new_order", SYSTEM, {"order": {"id": "A1", "room": "F-024"}}), 0.0)
        code = next(m.data["code"] for m in outcome.messages if m.action == "order_code")
        return code, next(r.data["id"] for r in outcome.records if r.kind == "audit")

    assert first_code_and_audit_id(7) == first_code_and_audit_id(7)
    assert first_code_and_audit_id(7) != first_code_and_audit_id(8)
