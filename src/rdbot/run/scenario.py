"""A scenario: a seeded simulated run to completion, measured - deliveries, safety, localisation, speed."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.vocab import Message

_CLOSED = {"delivered", "cancelled", "failed"}
_AT_REST = {"MISSION_IDLE", "NEEDS_CHARGE"}
_END = {"delivered": "delivery", "cancelled": "cancellation", "failed": "failure"}  # how an order closed


@dataclass(slots=True)
class _Tally:
    """What the scenario watches as it runs: each order's fate, and the localisation error."""

    started: dict[str, float] = field(default_factory=dict)
    rooms: dict[str, str] = field(default_factory=dict)  # order id -> room, from when it is placed
    # order id -> (time, status, reason) once the order is closed
    ended: dict[str, tuple[float, str, str | None]] = field(default_factory=dict)
    errors: list[float] = field(default_factory=list)
    after_fix: list[float] = field(default_factory=list)
    fix_pending: bool = False
    alerts: list[str] = field(default_factory=list)

    def hear(self, now: float, message: Message) -> None:
        data = message.data
        if message.action == "order_code":
            self.started.setdefault(str(data["id"]), now)
            self.rooms.setdefault(str(data["id"]), str(data["room"]))
        elif message.action == "status_update":
            order = data.get("order") or {}
            status = str(order.get("status"))
            if status in _CLOSED and order.get("id") not in self.ended:
                self.ended[str(order["id"])] = (now, status, order.get("reason"))
        elif message.action == "recalibration":
            self.fix_pending = True
        elif message.action == "alert":
            self.alerts.append(str(data.get("msg") or data.get("text") or data))


class Scenario:
    """Watches a simulation from its start and tells, when asked, how it went.

    Create it before the simulation's first step (it must hear every order being placed); step
    the simulation yourself if a test needs to act mid-way, then `run()` it to completion.
    """

    def __init__(self, sim: Simulation, *, sample_s: float = 0.5) -> None:
        self.sim = sim
        self._tally = _Tally()
        self._sample_s = sample_s
        self._next_sample = sim.now
        self._sim_s = 0.0
        self._wall_s = 0.0
        sim.service.subscribe(lambda message: self._tally.hear(sim.now, message))

    def _sample(self) -> None:
        tally, sim = self._tally, self.sim
        self._next_sample += self._sample_s
        error = sim.localisation_error()
        tally.errors.append(error)
        if tally.fix_pending:
            tally.after_fix.append(error)
            tally.fix_pending = False

    def run(
        self, *, max_sim_s: float | None = None, progress: Callable[[float, float], None] | None = None
    ) -> dict[str, Any]:
        """Step until every ordered delivery is closed and the robot is at rest; the summary."""
        sim, tally = self.sim, self._tally
        limit = max_sim_s if max_sim_s is not None else 120.0 + 900.0 * max(1, len(sim.options.orders))
        wall_start, sim_start = time.perf_counter(), sim.now
        while sim.now - sim_start < limit:
            sim.step()
            if sim.now >= self._next_sample:
                self._sample()
                if progress is not None:
                    progress(sim.now - sim_start, limit)
                settled = len(tally.ended) >= len(tally.started) >= len(sim.options.orders)
                if settled and sim.state in _AT_REST:
                    break
        self._wall_s += time.perf_counter() - wall_start
        self._sim_s += sim.now - sim_start
        return summary(sim, tally, self._sim_s, self._wall_s)


def run(
    sim: Simulation, *, max_sim_s: float | None = None, progress: Callable[[float, float], None] | None = None
) -> dict[str, Any]:
    """Run a fresh `sim` to completion (see `Scenario`); the summary dict."""
    return Scenario(sim).run(max_sim_s=max_sim_s, progress=progress)


def summary(sim: Simulation, tally: _Tally, sim_s: float, wall_s: float) -> dict[str, Any]:
    """The scenario's figures with stable keys (see `rdbot scenario run --help`)."""
    deliveries = []
    for order_id, started in sorted(tally.started.items(), key=lambda item: item[1]):
        ended = tally.ended.get(order_id)
        deliveries.append({
            "id": order_id,
            "room": tally.rooms.get(order_id),
            "status": ended[1] if ended else "unfinished",
            "reason": ended[2] if ended else "the scenario ended before this order closed",
            "duration_s": round(ended[0] - started, 1) if ended else None,
        })
    snap = sim.service.core.snapshot()
    telemetry = snap["telemetry"]
    base_stats = sim.base.protocol_stats
    errors = tally.errors or [0.0]
    world = sim.world
    return {
        "site": sim.site.name,
        "seed": sim.options.seed,
        "delivered": sum(d["status"] == "delivered" for d in deliveries),
        "failed": sum(d["status"] not in ("delivered", "unfinished") for d in deliveries),
        "unfinished": sum(d["status"] == "unfinished" for d in deliveries),
        "deliveries": deliveries,
        "collisions": len(world.collisions),
        "collision_log": [
            {"time_s": round(c.time_s, 2), "x": round(c.x, 2), "y": round(c.y, 2), "what": c.what.name}
            for c in world.collisions
        ],
        "min_clearance_m": round(world.min_clearance_m, 3) if math.isfinite(world.min_clearance_m) else None,
        "loc_error_mean_m": round(sum(errors) / len(errors), 3),
        "loc_error_max_m": round(max(errors), 3),
        "loc_error_after_fix_m": _mean(tally.after_fix),
        "protocol_errors": {
            "telemetry_crc_failures": telemetry["crc_failures"],
            "telemetry_dropped_bytes": telemetry["dropped_bytes"],
            "command_dropped_bytes": base_stats.dropped_bytes,
            "command_unknown_actions": base_stats.unknown_actions,
            "command_crc_failures": base_stats.crc_failures,
            "telemetry_implausible": sim.service.core.telemetry_implausible,
        },
        "camera": {"mode": "frames" if sim.options.camera_frames else "geometric",
                   **world.camera.stats.as_dict()},
        "alerts": len(tally.alerts),
        "distance_m": round(world.distance_m, 1),
        "final_state": snap["state"],
        "battery_pct": world.battery_pct,
        "sim_s": round(sim_s, 1),
        "wall_s": round(wall_s, 2),
        "rtf": round(sim_s / wall_s, 1) if wall_s > 0 else None,
    }


def _mean(values: list[float]) -> float | None:
    return round(sum(values) / len(values), 3) if values else None


def format_summary(result: dict[str, Any]) -> str:
    """The summary as a person reads it."""
    lines = [f"site {result['site']}, seed {result['seed']}: {result['delivered']} delivered, "
             f"{result['failed']} failed, {result['unfinished']} unfinished"]
    for d in result["deliveries"]:
        took = ""
        if d["duration_s"] is not None:
            took = f", took {d['duration_s']:.0f} s from order to {_END[d['status']]}"
        why = f" ({d['reason']})" if d["status"] != "delivered" and d["reason"] else ""
        lines.append(f"  {d['id']}  {d['room'] or '?':8} {d['status']}{took}{why}")
    clearance = result["min_clearance_m"]
    lines += [
        f"collisions {result['collisions']}, minimum clearance "
        + (f"{clearance:.2f} m" if clearance is not None else "-"),
        f"localisation error: mean {result['loc_error_mean_m']:.2f} m, max {result['loc_error_max_m']:.2f} m"
        + (f", error just after a marker fix {result['loc_error_after_fix_m']:.2f} m"
           if result["loc_error_after_fix_m"] is not None else ""),
        "protocol errors: " + ", ".join(f"{k} {v}" for k, v in result["protocol_errors"].items()),
        _camera_line(result["camera"]),
        f"alerts {result['alerts']}, distance {result['distance_m']} m, battery {result['battery_pct']} %, "
        f"final state {result['final_state']}",
        f"simulated {result['sim_s']:.0f} s in {result['wall_s']:.1f} s wall: {result['rtf']}x real time",
    ]
    return "\n".join(lines)


def _camera_line(camera: dict[str, Any]) -> str:
    line = f"camera ({camera['mode']}): {camera['frames']} frames, {camera['in_sight']} markers in sight"
    if camera["detection_rate"] is None:
        return line
    line += f", {100 * camera['detection_rate']:.1f} % detected, {camera['false_ids']} false ids"
    if camera["range_error_mean_m"] is not None:
        line += (f"; sighting error: range mean {camera['range_error_mean_m']:.3f} m "
                 f"(max {camera['range_error_max_m']:.3f} m), "
                 f"bearing mean {camera['bearing_error_mean_deg']:.2f}°")
    return line


def simulation(site: Any, data_dir: Path, options: SimOptions) -> Simulation:
    """A fresh simulation with its store in `data_dir`."""
    data_dir.mkdir(parents=True, exist_ok=True)
    return Simulation(site, data_dir / "rdbot.sqlite", options)
