"""The base reads both command forms (0xAA until a valid 0xAC), answers in the last one's: docs/wire.md."""

from rdbot.base import BaseConfig, BaseMode
from rdbot.protocol import Action, CheckedTelemetry, Command, Form, Telemetry, odometer_step


def test_telemetry_is_seed_until_a_checked_command_then_stays_checked(rig):
    assert all(isinstance(p, Telemetry) for _, p in rig.packets)  # calibrated on seed heartbeats
    rig.send(Action.HEARTBEAT, form=Form.CHECKED)
    rig.run(200)
    assert isinstance(rig.packets[-1][1], CheckedTelemetry)
    bad = bytearray(Command(Action.HEARTBEAT).to_bytes(Form.CHECKED))
    bad[6] ^= 0x80
    rig.send_raw(bytes(Command(Action.HEARTBEAT).to_bytes()) + bytes(bad))  # valid seed, then a bad checked
    rig.run(200)
    assert isinstance(rig.packets[-1][1], CheckedTelemetry)  # the seed one refused (the latch)
    assert rig.controller.protocol_stats.crc_failures == 1
    assert rig.controller.protocol_stats.seed_refused == 1


def test_a_fresh_base_sends_the_seed_form(make_rig):
    rig = make_rig()
    rig.run(200)
    assert rig.packets and all(isinstance(p, Telemetry) for _, p in rig.packets)


def test_the_odometer_sums_what_the_deltas_would_have_said(make_rig):
    rig = make_rig(BaseConfig(watchdog_s=100.0))
    rig.calibrate()
    rig.send(Action.FWD, 255, form=Form.CHECKED)
    rig.run(5000)
    forward = len(rig.packets)
    rig.send(Action.BACK, 255, form=Form.CHECKED)
    rig.run(1500)
    rig.send(Action.STOP, form=Form.CHECKED)
    rig.run(200)
    checked = [p.odometer_cm for _, p in rig.packets if isinstance(p, CheckedTelemetry)]
    steps = [odometer_step(a, b) for a, b in zip(checked, checked[1:], strict=False)]
    ahead = sum(steps[: forward - (len(rig.packets) - len(checked))])
    assert ahead > 128  # further than the odometer's range: it wrapped
    assert sum(steps) < ahead  # then it came back
    # Every fifth packet lost: the odometer still gives the whole distance between the ones kept.
    kept = checked[::5]
    recovered = sum(odometer_step(a, b) for a, b in zip(kept, kept[1:], strict=False))
    assert recovered == sum(steps[: (len(kept) - 1) * 5])


def test_a_checked_command_with_a_bad_crc_does_not_feed_the_watchdog(make_rig):
    rig = make_rig(BaseConfig())
    rig.calibrate()
    rig.send(Action.FWD, form=Form.CHECKED)
    rig.run(100)
    assert rig.controller.mode is BaseMode.FORWARD
    bad = bytearray(Command(Action.HEARTBEAT).to_bytes(Form.CHECKED))
    bad[3] ^= 0x04
    for _ in range(40):  # 4 s of damaged heartbeats, one every 100 ms
        rig.send_raw(bytes(bad))
        rig.run(100)
    assert rig.controller.mode is BaseMode.WATCHDOG_STOP
    assert rig.controller.protocol_stats.crc_failures == 40


def test_the_front_obstacle_stop_holds_whatever_form_the_brain_speaks(rig):
    rig.send(Action.FWD, form=Form.CHECKED)
    rig.run(300)
    rig.set(front_cm=rig.config.front_stop_cm - 1)
    rig.run(20)
    assert rig.wheels == (0, 0)
    rig.send(Action.FWD, form=Form.CHECKED)  # refused until the front is clear
    rig.run(100)
    assert rig.wheels == (0, 0) and rig.controller.stats.refused == 1
