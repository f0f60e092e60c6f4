"""The soak's cores without I/O: the seeded fault plan, and each invariant catching what breaks it."""

from itertools import islice

import pytest

from rdbot.run.soakcheck import (
    Invariant,
    LineWatch,
    Violation,
    check_audit,
    check_collisions,
    check_memory,
    check_orders,
    check_reconnects,
)
from rdbot.run.soakplan import DASHBOARDS, Fault, FaultKind, Rates, noise, plan, rooms
from rdbot.run.soakreport import format_summary


def test_the_plan_is_the_seeds_and_differs_between_seeds():
    assert plan(7, 10, 60) == plan(7, 10, 60)
    assert plan(7, 10, 60) != plan(8, 10, 60)
    assert noise(7, plan(7, 10, 60)[0]) == noise(7, plan(7, 10, 60)[0])
    drawn = list(islice(rooms(3, ["a", "b", "c"]), 30))
    assert drawn == list(islice(rooms(3, ["a", "b", "c"]), 30)) and set(drawn) == {"a", "b", "c"}


def test_every_kind_recurs_in_order_within_its_bounds_and_ends_before_the_end():
    minutes, rates = 60, Rates()
    faults = plan(1, minutes, 90)
    assert [f.at_s for f in faults] == sorted(f.at_s for f in faults)
    assert all(f.at_s + f.duration_s < minutes * 60 for f in faults)
    kinds = {kind: [f for f in faults if f.kind is kind] for kind in FaultKind}
    kills = [f.at_s for f in kinds[FaultKind.KILL]]
    gaps = [b - a for a, b in zip(kills, kills[1:], strict=False)]
    assert all(45 <= g <= 135 for g in gaps) and 60 * minutes / 135 <= len(kills) <= 60 * minutes / 45
    assert all(rates.cut_s[0] <= f.duration_s <= rates.cut_s[1] for f in kinds[FaultKind.CUT])
    assert all(rates.noise_bytes[0] <= f.size <= rates.noise_bytes[1] and f.end in (0, 1)
               for f in kinds[FaultKind.NOISE])
    assert {f.end for f in kinds[FaultKind.NOISE]} == {0, 1}
    assert all(1 <= f.size <= DASHBOARDS for f in kinds[FaultKind.CLIENTS])
    assert all(len(kinds[kind]) >= 10 for kind in FaultKind)


@pytest.mark.parametrize(("args", "name"),
                         [((-1, 3, 60), "seed"), ((0, 0, 60), "minutes"), ((0, 3, 0), "kill_every_s")])
def test_a_bad_argument_is_named(args, name):
    with pytest.raises(ValueError, match=name):
        plan(*args)


# -- orders and their audit trail ------------------------------------------------------------------

def _trail(order_id, *events, start=1):
    rows = []
    for seq, event in enumerate(events, start=start):
        event, _, detail = event.partition(":")
        rows.append({"seq": seq, "id": f"run-{seq}", "event": event, "order_id": order_id,
                     "detail": detail, "at_s": float(seq)})
    return rows


DELIVERED = ("created", "started", "arrived", "loaded", "code_attempt:wrong", "code_attempt:right",
             "hatch_opened:event 2", "tray_removed:event 2", "delivered")


def test_a_delivery_with_its_whole_evidence_and_a_cancel_with_its_reason_hold():
    audit = _trail("o-1", *DELIVERED) + _trail("o-2", "created", "cancelled:cancelled by infirmier", start=10)
    orders = [{"id": "o-1", "status": "delivered", "reason": None},
              {"id": "o-2", "status": "cancelled", "reason": "cancelled by infirmier"}]
    assert check_orders(orders, audit, ["o-1", "o-2"], 100.0) == []


@pytest.mark.parametrize(("events", "status", "invariant", "says"), [
    (("created", "started"), "active", Invariant.ORDERS, "never ended"),
    (DELIVERED + ("cancelled:by staff",), "delivered", Invariant.ORDERS, "2 time(s)"),
    (DELIVERED + ("delivered",), "delivered", Invariant.ORDERS, "2 time(s)"),
    (("created", "loaded", "hatch_opened:event 2", "tray_removed:event 2", "delivered"), "delivered",
     Invariant.EVIDENCE, "without right code"),
    (("created", "code_attempt:right", "tray_removed:event 2", "delivered"), "delivered",
     Invariant.EVIDENCE, ""),
    (("created", "code_attempt:right", "tray_removed:event 2", "hatch_opened:event 2", "delivered"),
     "delivered", Invariant.EVIDENCE, ""),
    (("created", "hatch_opened:event 2", "tray_removed:event 2", "code_attempt:right", "delivered"),
     "delivered", Invariant.EVIDENCE, ""),
    (("created", "failed:"), "failed", Invariant.ORDERS, "no reason"),
    (("created", "cancelled:by staff"), "delivered", Invariant.ORDERS, "is delivered"),
])
def test_an_order_that_breaks_the_rules_is_one_violation_naming_it(events, status, invariant, says):
    reason = None if status == "delivered" or events[-1] == "failed:" else "by staff"
    order = {"id": "o-9", "status": status, "reason": reason}
    found = check_orders([order], _trail("o-9", *events), ["o-9"], 50.0)
    assert [v.invariant for v in found] == [invariant]
    assert "o-9" in found[0].evidence and says in found[0].evidence


def test_an_order_accepted_but_not_stored_is_a_violation():
    found = check_orders([], [], ["o-3"], 70.0)
    assert [(v.at_s, v.invariant) for v in found] == [(70.0, Invariant.ORDERS)]


def test_audit_rows_with_a_hole_in_the_store_or_in_a_run_are_violations():
    good = [{"seq": 1, "id": "aa-1", "at_s": 1.0}, {"seq": 2, "id": "brain-bb-1", "at_s": 2.0},
            {"seq": 3, "id": "aa-2", "at_s": 3.0}, {"seq": 4, "id": "cc-1", "at_s": 4.0}]
    assert check_audit(good) == []
    hole = [good[0], good[1], good[3]]
    assert [v.evidence for v in check_audit(hole)] == ["audit row 4 follows row 2: rows are missing"]
    skipped = [*good, {"seq": 5, "id": "aa-4", "at_s": 5.0}]
    assert [v.evidence for v in check_audit(skipped)] == ["audit row 5 is aa-4 after aa-2"]


# -- the line, collisions, memory, dashboards --------------------------------------------------------

def _feed(watch, packets):
    return [watch.telemetry(cm, deg, float(i)) for i, (cm, deg) in enumerate(packets)]


DRIVE, PIVOT, STILL = (2, 0), (0, 6), (0, 0)


def test_the_base_may_move_until_its_watchdog_halt_and_must_be_still_after():
    watch = LineWatch(limit_s=3.0, period_s=0.05, coast_s=0.15)
    watch.command()
    # packet 62 covers the halt's tick (at or after 3 s): its distance is the base's last
    assert not any(_feed(watch, [DRIVE] * 62 + [STILL] * 100))
    assert watch.losses == 1 and watch.latest_stop_s == pytest.approx(3.10)
    watch.command()
    found = _feed(watch, [DRIVE] * 63)
    assert found[-1] is not None and found[-1].invariant is Invariant.STOP
    assert "(2 cm, 0 deg)" in found[-1].evidence and "packet 63 after it" in found[-1].evidence
    assert len(watch.violations) == 1


def test_the_gyro_may_report_the_body_braking_after_the_halt():
    watch = LineWatch(limit_s=3.0, period_s=0.05, coast_s=0.15)
    watch.command()
    braking = [PIVOT] * 62 + [(0, 3), (0, 1), (0, 1)]  # as a pivot cut off by the watchdog reports it
    assert not any(_feed(watch, braking + [STILL] * 10))
    watch.command()
    found = _feed(watch, braking + [(0, 1)])
    assert found[-1] is not None and "(0 cm, 1 deg)" in found[-1].evidence
    watch.command()
    found = _feed(watch, [PIVOT] * 62 + [(1, 0)])  # distance after the halt's packet: no braking excuse
    assert found[-1] is not None


def test_a_command_rearms_the_watch_and_idle_packets_are_fine():
    watch = LineWatch()
    for _ in range(5):
        watch.command()
        assert not any(_feed(watch, [DRIVE] * 50))
    assert not any(_feed(watch, [STILL] * 500))
    assert watch.violations == [] and watch.losses == 1


def test_collisions_memory_and_reconnects():
    said = [(3.0, "virtual base ready"), (9.5, "collision at 19.00 s simulated: ... touched a wall")]
    assert [(v.at_s, v.invariant) for v in check_collisions(said)] == [(9.5, Invariant.COLLISION)]
    samples = [(1.0, 10, 200.0), (2.0, 10, 600.0), (3.0, 10, 700.0), (4.0, 11, 300.0)]
    assert [(v.at_s, v.invariant) for v in check_memory(samples, 512)] == [(2.0, Invariant.MEMORY)]
    drops = [(10.0, 2.0), (20.0, 200.0), (30.0, None), (490.0, None)]
    found = check_reconnects(drops, 150.0, 500.0)
    assert [v.at_s for v in found] == [20.0, 30.0]


def test_a_fault_describes_itself():
    assert "5.5 s" in Fault(1.0, FaultKind.CUT, duration_s=5.5).describe()
    assert "base" in Fault(1.0, FaultKind.NOISE, size=30, end=1).describe()


def test_the_summary_names_the_first_violation_or_says_all_held():
    figures = {"took_s": 240.0, "minutes": 3, "kill_every_s": 60, "seed": 4, "speed": 2.0,
               "faults": {str(k): 1 for k in FaultKind}, "dashboards_dropped": 3, "audit_rows": 40,
               "orders": {"placed": 5, "refused": 1, "codes_typed": 2, "delivered": 2, "cancelled": 3,
                          "failed": 0, "open": 0},
               "line": {"silences": 4, "limit_s": 3.0, "latest_stop_s": 3.05},
               "brain": {"workers": 3, "sampled": 3, "rss_peak_mb": 290.0, "rss_limit_mb": 512},
               "reconnects": {"made": 3, "tried": 3, "slowest_s": 9.5,
                              "refused": {"ConnectionError 503": 4, "ConnectionRefusedError": 9}},
               "collisions": 0}
    held = format_summary(figures, [])
    assert "faults injected: 5 (kill 1, cut 1, noise 1, clients 1, flood 1)" in held
    assert "attempts refused: 4 ConnectionError 503, 9 ConnectionRefusedError" in held
    assert "2 delivered" in held and held.endswith(")") and "invariants: all held" in held
    late = Violation(90.0, Invariant.COLLISION, "collision at 180.00 s simulated: ... touched a wall")
    early = Violation(12.5, Invariant.STOP, "the base reported motion more than 3.00 s after ...")
    broken = format_summary(figures, [late, early])
    assert "2 violation(s); the first:    12.5 s  the base still within 3 s" in broken


def test_the_wire_tap_reads_real_packets_into_the_watch():
    from rdbot.protocol import Command, Telemetry
    from rdbot.protocol.packets import Action
    from rdbot.run.soak import WireTap

    tap = WireTap(clock=lambda: 42.0)
    moving = Telemetry(200, 200, 200, 200, 0, 0, 0, 2, 90).to_bytes()
    still = Telemetry(200, 200, 200, 200, 0, 0, 0, 0, 90).to_bytes()
    tap.delivered(1, Command(Action.FWD, 0).to_bytes())
    for _ in range(62):
        tap.sent(1, moving)
    tap.sent(0, Command(Action.FWD, 0).to_bytes())  # sent by the brain, never delivered: re-arms nothing
    tap.delivered(0, moving)  # telemetry reaching the brain is not a command either
    tap.sent(1, still * 5)
    assert tap.watch.violations == []
    tap.sent(1, moving)
    assert [(v.at_s, v.invariant) for v in tap.watch.violations] == [(42.0, Invariant.STOP)]
    tap.delivered(1, b"\x00\xff" + Command(Action.HEARTBEAT, 0).to_bytes())  # noise, then a command
    tap.sent(1, moving * 10)
    assert len(tap.watch.violations) == 1
