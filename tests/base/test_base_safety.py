"""Local safety: front, back and side obstacle stops, the 3 s watchdog, and what does or does not feed it."""

from __future__ import annotations

import struct

from rdbot.base import BaseMode
from rdbot.protocol import Action, Event


def cruising(rig) -> None:
    rig.send(Action.FWD)
    rig.run(500)
    assert rig.wheels == (180, 180)


def test_front_obstacle_stops_in_the_same_tick_as_the_reading(rig):
    cruising(rig)
    rig.set(front_cm=19)
    out = rig.tick()
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    assert rig.controller.mode is BaseMode.OBSTACLE_STOP
    assert rig.controller.stats.obstacle_stops == 1


def test_every_obstacle_stop_shows_obstacle_on_the_lcd(rig):
    cruising(rig)
    rig.set(front_cm=19)
    assert rig.tick().lcd == ("Obstacle !".ljust(16), " " * 16)
    rig.send(Action.LCD_MSG, 4)
    rig.set(front_cm=100)
    rig.send(Action.BACK)
    rig.run(300)
    rig.set(back_cm=10)
    assert rig.tick().lcd == ("Obstacle !".ljust(16), " " * 16)
    assert rig.controller.stats.obstacle_stops == 2


def test_at_most_eight_events_wait_and_a_ninth_drops_the_oldest(rig):
    cruising(rig)
    rig.tick()  # the packet due at the end of the cruise
    first = len(rig.packets)
    for _ in range(9):  # nine stops before one packet can carry them: only the newest eight are sent
        rig.set(front_cm=100)
        rig.send(Action.FWD)
        rig.tick()
        rig.set(front_cm=10)
        rig.tick()
    assert len(rig.packets) == first, "the 18 ms of stops fall between two packets"
    rig.run(3000)
    events = [p.event for _, p in rig.packets[first:]]
    assert rig.controller.stats.obstacle_stops == 9
    assert events.count(Event.OBSTACLE) == 3 * 8


def test_front_at_exactly_20_cm_does_not_stop(rig):
    cruising(rig)
    rig.set(front_cm=20)
    rig.run(100)
    assert rig.wheels == (180, 180)


def test_obstacle_is_reported_as_event_1_in_exactly_3_consecutive_packets(rig):
    cruising(rig)
    first = len(rig.packets)
    rig.set(front_cm=10)
    rig.run(500)
    events = [p.event for _, p in rig.packets[first:]]
    assert events[:4] == [Event.OBSTACLE] * 3 + [Event.NONE]
    assert events.count(Event.OBSTACLE) == 3


def test_stays_stopped_while_blocked_and_does_not_resume_by_itself(rig):
    cruising(rig)
    rig.set(front_cm=10)
    rig.tick()
    rig.send(Action.FWD)  # refused while the front is blocked
    rig.run(300)
    assert rig.wheels == (0, 0)
    assert rig.controller.stats.refused == 1
    rig.set(front_cm=150)
    rig.run(300)
    assert rig.wheels == (0, 0)
    assert rig.controller.mode is BaseMode.STOPPED
    rig.send(Action.FWD)
    rig.run(300)
    assert rig.wheels[0] > 0


def test_an_obstacle_hold_still_allows_a_pivot_to_evade(rig):
    cruising(rig)
    rig.set(front_cm=10)
    rig.tick()
    rig.send(Action.LEFT, 90)
    rig.run(50)
    assert rig.controller.mode is BaseMode.PIVOT_LEFT
    assert rig.wheels[0] < 0 < rig.wheels[1]


def test_back_obstacle_stops_only_while_reversing(rig):
    rig.set(back_cm=5)
    cruising(rig)  # forward with something close behind: fine
    rig.send(Action.STOP)
    rig.tick()
    rig.set(back_cm=100)
    rig.send(Action.BACK)
    rig.run(500)
    assert rig.wheels == (-180, -180)
    rig.set(back_cm=14)
    out = rig.tick()
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    rig.send(Action.BACK)  # refused until the back clears
    rig.run(100)
    assert rig.wheels == (0, 0)


def test_a_side_ranger_under_6_cm_stops_forward_motion_in_the_same_tick(rig):
    cruising(rig)
    rig.set(left_cm=6)
    rig.run(100)
    assert rig.wheels[0] > 0, "6 cm is not under the side stop"
    rig.set(left_cm=5)
    out = rig.tick()
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    assert rig.controller.mode is BaseMode.OBSTACLE_STOP
    assert rig.controller.stats.obstacle_stops == 1
    assert out.lcd[0] == "Obstacle !".ljust(16)
    rig.run(200)
    assert Event.OBSTACLE in [p.event for _, p in rig.packets[-4:]]


def test_a_side_hold_refuses_both_drives_allows_a_pivot_and_clears_with_both_sides(rig):
    cruising(rig)
    rig.set(right_cm=3)
    rig.tick()
    for action in (Action.FWD, Action.BACK):
        rig.send(action)
        rig.run(100)
        assert rig.wheels == (0, 0), action
    assert rig.controller.stats.refused == 2
    rig.send(Action.LEFT, 90)  # the round body turns in place without touching: turning away is allowed
    rig.run(50)
    assert rig.controller.mode is BaseMode.PIVOT_LEFT
    rig.send(Action.STOP)
    rig.set(right_cm=6)
    rig.tick()
    rig.send(Action.BACK)
    rig.run(500)
    assert rig.wheels == (-180, -180)


def test_a_side_ranger_under_6_cm_stops_a_reversing_robot_too(rig):
    rig.send(Action.BACK)
    rig.run(500)
    rig.set(left_cm=2)
    out = rig.tick()
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    assert rig.controller.mode is BaseMode.OBSTACLE_STOP


def test_front_obstacle_does_not_stop_a_reversing_robot(rig):
    rig.send(Action.BACK)
    rig.run(500)
    rig.set(front_cm=5)
    rig.run(100)
    assert rig.wheels == (-180, -180)


def heartbeat_then_drive(rig) -> int:
    rig.send(Action.FWD)
    rig.tick()
    return rig.ms - rig.step_ms  # the time the last packet arrived


def test_watchdog_stops_at_3_s_without_a_packet_not_at_2_9(rig):
    fed = heartbeat_then_drive(rig)
    rig.run(fed + 2900 - rig.ms + 1)  # up to and including t = fed + 2.9 s
    assert rig.wheels == (180, 180)
    rig.run(fed + 3000 - rig.ms)  # up to t = fed + 2.999 s
    assert rig.wheels == (180, 180)
    out = rig.tick()  # t = fed + 3.000 s
    assert (out.left.pwm, out.right.pwm) == (0, 0)
    assert rig.controller.mode is BaseMode.WATCHDOG_STOP
    assert rig.controller.stats.watchdog_trips == 1


def test_after_the_watchdog_a_heartbeat_rearms_but_only_a_command_moves(rig):
    heartbeat_then_drive(rig)
    rig.run(3100)
    rig.send(Action.HEARTBEAT)
    rig.run(200)
    assert rig.controller.mode is BaseMode.STOPPED
    assert rig.wheels == (0, 0)
    rig.send(Action.FWD)
    rig.run(200)
    assert rig.controller.mode is BaseMode.FORWARD


def test_heartbeats_keep_the_watchdog_fed(rig):
    heartbeat_then_drive(rig)
    for _ in range(5):
        rig.run(2000)
        rig.send(Action.HEARTBEAT)
    rig.run(100)
    assert rig.wheels == (180, 180)


def test_an_unknown_action_is_ignored_and_does_not_feed_the_watchdog(rig):
    fed = heartbeat_then_drive(rig)
    rig.run(2000)
    rig.send_raw(struct.pack("<BBi", 0xAA, 10, 1))  # action 10 does not exist
    rig.send_raw(struct.pack("<BBi", 0xAA, 200, 0))
    rig.run(fed + 3000 - rig.ms)
    assert rig.wheels == (180, 180)  # ignored: nothing changed
    rig.tick()
    assert rig.wheels == (0, 0)  # and the watchdog still tripped at 3 s
    assert rig.controller.protocol_stats.unknown_actions == 2


def test_commands_split_across_ticks_and_garbage_between_them_still_work(rig):
    data = b"\x01\x02\xbb" + struct.pack("<BBi", 0xAA, Action.FWD, 0) + b"\x00\xff"
    for byte in data:
        rig.send_raw(bytes([byte]))
        rig.tick()
    rig.run(500)
    assert rig.wheels == (180, 180)
    assert rig.controller.protocol_stats.dropped_bytes == 5


def test_bad_drive_arguments_are_ignored_and_counted(rig):
    rig.send(Action.FWD, 256)
    rig.send(Action.BACK, -1)
    rig.run(100)
    assert rig.wheels == (0, 0)
    assert rig.controller.stats.bad_arguments == 2
