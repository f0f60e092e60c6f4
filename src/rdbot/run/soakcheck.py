"""The chaos soak's invariants, without I/O: what was observed in, the violations (time, evidence) out.

- `check_orders`: every order ends exactly once, delivered or cancelled/failed with a reason, never
  both; a delivery has its whole evidence in the audit trail, in order: the right code
  (`code_attempt` "right"), then `hatch_opened`, `tray_removed`, `delivered`.
- `check_audit`: the audit rows are gap-free: the store's sequence is 1..n, and each brain run's
  row ids (`<run>-<k>`) count 1, 2, 3... in the order they were stored.
- `LineWatch`: the base's own safety, watched on the wire. It is told each valid command that
  reached the base and each telemetry packet the base sent (the cm and degrees it reports); motion
  that certainly happened after the base's watchdog halt is a violation. Time is the base's: one
  packet per telemetry period. A packet reports the motion of the period before it, so packet j
  after a command reports motion later than (j - 2) periods after it. The base halts at its first
  tick at or after `limit_s` (docs/soak.md): the packet that covers that tick may still report
  its distance (and the sub-cm carry it completes), so distance counts from one period past the
  limit; the gyro reports the body braking after the halt, so a turn counts from `coast_s` later.
- `check_collisions`, `check_memory` (every RSS sample of the brain worker under the ceiling) and
  `check_reconnects` (a dashboard that dropped is greeted again within the bound).
"""

from __future__ import annotations

import enum
import re
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

CLOSED = ("delivered", "cancelled", "failed")
_ENDS = {"delivered", "cancelled", "failed"}
_EVIDENCE = ("hatch_opened", "tray_removed", "delivered")


class Invariant(enum.StrEnum):
    """What the soak checks, as the summary names it."""

    ORDERS = "every order ends once, with its reason"
    EVIDENCE = "every delivery has code, hatch and tray in the audit trail"
    AUDIT = "audit rows gap-free"
    STOP = "the base still within 3 s of losing the line"
    COLLISION = "no collision"
    MEMORY = "the brain's memory bounded"
    DASHBOARDS = "dropped dashboards are greeted again"
    STACK = "the supervisor and the base keep running"


@dataclass(frozen=True, slots=True)
class Violation:
    """One broken invariant: when (seconds into the soak), which, and the evidence."""

    at_s: float
    invariant: Invariant
    evidence: str

    def describe(self) -> str:
        """One line for the summary."""
        return f"{self.at_s:7.1f} s  {self.invariant}: {self.evidence}"


def check_orders(orders: Sequence[Mapping[str, Any]], audit: Sequence[Mapping[str, Any]],
                 placed: Iterable[str], end_s: float) -> list[Violation]:
    """Each order of the store and each one the soak saw accepted (`placed`) against the audit trail.

    `audit` rows carry `seq`, `event`, `order_id`, `detail` and `at_s` (seconds into the soak);
    an order still open at the end is a violation at `end_s`.
    """
    rows: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
    for row in sorted(audit, key=lambda r: r["seq"]):
        if row.get("order_id"):
            rows[str(row["order_id"])].append(row)
    stored = {str(o["id"]): o for o in orders}
    found: list[Violation] = []
    for order_id in sorted(set(stored) | set(placed)):
        order = stored.get(order_id)
        if order is None:
            found.append(Violation(end_s, Invariant.ORDERS, f"order {order_id} accepted but never stored"))
            continue
        found += _one_order(order, rows[order_id], end_s)
    return sorted(found, key=lambda v: v.at_s)


def _one_order(order: Mapping[str, Any], trail: list[Mapping[str, Any]], end_s: float) -> list[Violation]:
    order_id, status = order["id"], order["status"]
    ends = [r for r in trail if r["event"] in _ENDS]
    at_s = ends[-1]["at_s"] if ends else end_s
    if status not in CLOSED:
        return [Violation(end_s, Invariant.ORDERS, f"order {order_id} never ended: still {status}")]
    events = [r["event"] for r in ends]
    if events != [status]:
        return [Violation(at_s, Invariant.ORDERS,
                          f"order {order_id} is {status}, its trail ends it {len(ends)} time(s): {events}")]
    if status != "delivered":
        if not order.get("reason") or not ends[0].get("detail"):
            return [Violation(at_s, Invariant.ORDERS, f"order {order_id} {status} with no reason")]
        return []
    return _evidence(order_id, trail, at_s)


def _evidence(order_id: str, trail: list[Mapping[str, Any]], at_s: float) -> list[Violation]:
    events = [r["event"] for r in trail]
    last = len(events) - 1 - events[::-1].index("delivered")
    steps = tuple(events[last - 2:last + 1])
    right = [i for i, r in enumerate(trail[:last])
             if r["event"] == "code_attempt" and r.get("detail") == "right"]
    if steps != _EVIDENCE or not right or right[-1] > last - 2:
        return [Violation(at_s, Invariant.EVIDENCE,
                          f"order {order_id} delivered without right code, hatch, tray in order: {events}")]
    return []


_AUDIT_ID = re.compile(r"^(?P<run>.+)-(?P<k>\d+)$")


def check_audit(audit: Sequence[Mapping[str, Any]]) -> list[Violation]:
    """The store's sequence is 1..n with no hole, and every run's ids count up from 1 with no hole."""
    found: list[Violation] = []
    expected = 1
    counts: dict[str, int] = {}
    for row in sorted(audit, key=lambda r: r["seq"]):
        if row["seq"] != expected:
            found.append(Violation(row["at_s"], Invariant.AUDIT,
                                   f"audit row {row['seq']} follows row {expected - 1}: rows are missing"))
        expected = row["seq"] + 1
        match = _AUDIT_ID.match(str(row["id"]))
        if match is None:
            found.append(Violation(row["at_s"], Invariant.AUDIT, f"audit row {row['seq']}: id {row['id']!r}"))
            continue
        run, k = match["run"], int(match["k"])
        if k != counts.get(run, 0) + 1:
            found.append(Violation(row["at_s"], Invariant.AUDIT,
                                   f"audit row {row['seq']} is {row['id']} after {run}-{counts.get(run, 0)}"))
        counts[run] = k
    return found


class LineWatch:
    """The base must halt `limit_s` after the last valid command it received (its watchdog).

    `losses` counts the silences that outlasted the limit; `latest_stop_s` is, over them, the
    latest the base can have stopped after its last command (packet j's motion ends by j periods).
    `coast_s` is how long the body may still turn on the gyro after the halt: the wheels brake
    with a lag (the simulator's `brake_lag_s`, 0.04 s), so 0.15 s leaves under 0.2 degree to turn.
    """

    def __init__(self, limit_s: float = 3.0, period_s: float = 0.05, coast_s: float = 0.15) -> None:
        self.limit_s = limit_s
        self.period_s = period_s
        self.coast_s = coast_s
        self._since = 0  # telemetry packets since the last command
        self._last_motion = 0  # the packet, counted from the last command, that last reported motion
        self._heard_s = 0.0  # when the last command was heard (the caller's clock)
        self._tripped = False  # this silence outlasted the limit
        self._reported = False  # this silence's violation is recorded
        self.losses = 0
        self.latest_stop_s = 0.0
        self.violations: list[Violation] = []

    def command(self, at_s: float = 0.0) -> None:
        """A valid command reached the base at `at_s`: its watchdog is re-armed."""
        self._since = self._last_motion = 0
        self._heard_s = at_s
        self._tripped = self._reported = False

    def telemetry(self, moved_cm: int, turned_deg: int, at_s: float) -> Violation | None:
        """A packet from the base (the distance and turn it reports); the violation it shows, if any."""
        self._since += 1
        if moved_cm or turned_deg:
            self._last_motion = self._since
        after_s = (self._since - 2) * self.period_s  # this packet's motion, if any, came later than this
        if after_s >= self.limit_s and not self._tripped:
            self._tripped = True
            self.losses += 1
        if self._tripped:
            self.latest_stop_s = max(self.latest_stop_s, self._last_motion * self.period_s)
        halt = round(self.limit_s / self.period_s) + 2  # the last packet that can cover the halt's tick
        braked = halt + round(self.coast_s / self.period_s)  # the last that can report the body braking
        if not ((moved_cm and self._since > halt) or (turned_deg and self._since > braked)):
            return None
        heard_s = at_s - self._heard_s
        violation = Violation(at_s, Invariant.STOP, (
            f"the base reported motion ({moved_cm} cm, {turned_deg} deg) more than {after_s:.2f} s after "
            f"the last command it received (limit {self.limit_s:g} s; packet {self._since} after it, "
            f"{heard_s:.1f} s of the soak's clock)"))
        if not self._reported:
            self._reported = True
            self.violations.append(violation)
        return violation


def check_collisions(lines: Iterable[tuple[float, str]]) -> list[Violation]:
    """Each line the base printed about a collision (`rdbot.run.virtual_base.COLLISION_LINE`) is one."""
    return [Violation(at_s, Invariant.COLLISION, text) for at_s, text in lines
            if text.startswith("collision at")]


def check_memory(samples: Iterable[tuple[float, int, float]], limit_mb: float) -> list[Violation]:
    """Samples (seconds into the soak, pid, RSS in MB) over `limit_mb`: the first of each worker."""
    found: dict[int, Violation] = {}
    for at_s, pid, rss_mb in samples:
        if rss_mb > limit_mb and pid not in found:
            found[pid] = Violation(at_s, Invariant.MEMORY,
                                   f"brain worker {pid} at {rss_mb:.0f} MB resident (limit {limit_mb:g} MB)")
    return sorted(found.values(), key=lambda v: v.at_s)


def check_reconnects(drops: Iterable[tuple[float, float | None]], limit_s: float,
                     end_s: float) -> list[Violation]:
    """Drops (when, seconds until greeted again, None if never) greeted within `limit_s`."""
    found = []
    for at_s, after_s in drops:
        if after_s is None and end_s - at_s <= limit_s:
            continue  # still within its time when the soak ended
        if after_s is None or after_s > limit_s:
            took = "never" if after_s is None else f"only after {after_s:.1f} s"
            found.append(Violation(at_s, Invariant.DASHBOARDS,
                                   f"a dashboard dropped at {at_s:.1f} s was greeted again {took}"
                                   f" (limit {limit_s:g} s)"))
    return found
