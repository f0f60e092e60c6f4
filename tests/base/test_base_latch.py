"""The checked-form latch (docs/wire.md "Who sends which form"): after a valid 0xAC, 0xAA is refused."""

from rdbot.base import BaseMode
from rdbot.protocol import Action, CheckedTelemetry, Command, Form


def test_seed_commands_are_obeyed_until_a_valid_checked_one_then_refused(rig):
    rig.send(Action.FWD)  # the rig calibrated on seed heartbeats: the seed form is obeyed
    rig.run(200)
    assert rig.controller.mode is BaseMode.FORWARD
    bad = bytearray(Command(Action.STOP).to_bytes(Form.CHECKED))
    bad[2] ^= 0x01
    rig.send_raw(bytes(bad))  # a checked command whose CRC fails does not close the latch
    rig.send(Action.BACK)
    rig.run(200)
    assert rig.controller.mode is BaseMode.BACKWARD and rig.controller.protocol_stats.seed_refused == 0
    rig.send(Action.STOP, form=Form.CHECKED)
    rig.run(200)
    commands = rig.controller.stats.commands
    for action in (Action.FWD, Action.BACK, Action.LEFT, Action.HEARTBEAT):
        rig.send(action, 90)
    rig.run(200)
    assert rig.controller.mode is BaseMode.STOPPED and rig.wheels == (0, 0)
    assert rig.controller.protocol_stats.seed_refused == 4
    assert rig.controller.stats.commands == commands  # refused by the wire, never reaching a handler
    assert isinstance(rig.packets[-1][1], CheckedTelemetry)  # the telemetry form stays checked
    rig.send(Action.FWD, form=Form.CHECKED)
    rig.run(200)
    assert rig.controller.mode is BaseMode.FORWARD


def test_a_refused_seed_command_does_not_feed_the_watchdog(rig):
    rig.send(Action.FWD, form=Form.CHECKED)
    rig.tick()
    fed = rig.ms - rig.step_ms
    for _ in range(5):
        rig.run(500)
        rig.send(Action.HEARTBEAT)  # seed heartbeats, refused
    rig.run(fed + 3000 - rig.ms)
    assert rig.wheels == (180, 180)
    rig.tick()  # t = fed + 3.000 s: tripped, as if nothing had come
    assert rig.controller.mode is BaseMode.WATCHDOG_STOP
    assert rig.controller.protocol_stats.seed_refused == 5


def test_a_refused_seed_packet_swallows_nothing_the_scan_resumes_behind_its_header(rig):
    rig.send(Action.HEARTBEAT, form=Form.CHECKED)
    rig.tick()
    # Noise: 0xAA 0x01 reads as a seed FWD whose argument is the first bytes of the real command.
    rig.send_raw(b"\xaa\x01" + Command(Action.BACK, 120).to_bytes(Form.CHECKED))
    rig.run(200)
    assert rig.controller.mode is BaseMode.BACKWARD
    assert rig.controller.protocol_stats.seed_refused == 1


def test_a_restarted_base_obeys_the_seed_form_again(make_rig):
    rig = make_rig()
    rig.calibrate()
    rig.send(Action.HEARTBEAT, form=Form.CHECKED)
    rig.send(Action.FWD)
    rig.run(200)
    assert rig.controller.mode is BaseMode.STOPPED
    restarted = make_rig()  # a power cycle: a fresh controller has heard nothing
    restarted.calibrate()
    restarted.send(Action.FWD)
    restarted.run(200)
    assert restarted.controller.mode is BaseMode.FORWARD
