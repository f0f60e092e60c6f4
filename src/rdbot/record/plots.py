"""The scenario report's pictures, drawn with matplotlib's Agg backend (no display) as PNG bytes.

Each function takes the run's series (`Series`, read from its recording) and returns one PNG.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402 - the backend is chosen first
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from rdbot.sites import Site  # noqa: E402

NEAR_MISS_M = 0.25  # a person nearer than this to the robot's disc is a near-miss
_STATE_COLOURS = {
    "MISSION_IDLE": "#c8c8c8", "GOING_TO_KITCHEN": "#8fb8ff", "WAITING_LOADING": "#ffd27f",
    "GOING_TO_ROOM": "#4f86f7", "WAITING_DELIVERY": "#f7a54f", "RETURNING_HOME": "#7fd17f",
    "NEEDS_CHARGE": "#f26b6b",
}


@dataclass(slots=True)
class Series:
    """A run over time, one sample per picture: the brain's estimate and state, the world's truth."""

    t: list[float] = field(default_factory=list)  # seconds into the recording
    est: list[tuple[float, float]] = field(default_factory=list)
    true: list[tuple[float, float]] = field(default_factory=list)
    state: list[str] = field(default_factory=list)
    order: list[str | None] = field(default_factory=list)
    speed: list[float] = field(default_factory=list)
    battery: list[float] = field(default_factory=list)
    clearance: list[float] = field(default_factory=list)  # the smallest gap seen so far, m
    nearest_person: list[float] = field(default_factory=list)  # nan: nobody about
    people: list[list[list[float]]] = field(default_factory=list)

    @property
    def error(self) -> list[float]:
        """The localisation error, m."""
        return [math.hypot(ex - tx, ey - ty) for (ex, ey), (tx, ty) in zip(self.est, self.true, strict=True)]

    def near_misses(self) -> list[tuple[float, float, float]]:
        """(t, x, y) where a person first came nearer than NEAR_MISS_M, once per approach."""
        out, inside = [], False
        for now, gap, (x, y) in zip(self.t, self.nearest_person, self.true, strict=True):
            close = not math.isnan(gap) and gap < NEAR_MISS_M
            if close and not inside:
                out.append((now, x, y))
            inside = close
        return out


def _png(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


def floor_plan(site: Site, s: Series, collisions: Sequence[dict[str, Any]],
               trolleys: Sequence[Sequence[float]] = ()) -> bytes:
    """The plan with the true and estimated paths, where people walked, trolleys (x, y, length, width,
    θ), near-misses and collisions."""
    grid = site.grid()
    width, height = site.width_m, site.height_m
    fig, ax = plt.subplots(figsize=(6.0, 6.0 * height / width if width < height else 6.0))
    ax.imshow(grid.walls, cmap="Greys", extent=(0, grid.shape[1] * grid.cell_size_m,
                                                grid.shape[0] * grid.cell_size_m, 0), interpolation="nearest")
    for i, (x, y, long, wide, theta) in enumerate(trolleys):
        corner = (x - (long * math.cos(theta) - wide * math.sin(theta)) / 2,
                  y - (long * math.sin(theta) + wide * math.cos(theta)) / 2)
        ax.add_patch(Rectangle(corner, long, wide, angle=math.degrees(theta), color="#7a5230",
                               label=None if i else "trolley"))
    seen = [p for frame in s.people[::10] for p in frame]
    if seen:
        ax.scatter([p[0] for p in seen], [p[1] for p in seen], s=2, color="#e89a9a", label="people (truth)")
    if s.true:
        ax.plot(*zip(*s.true, strict=True), color="#e67e00", lw=1.6, label="true path")
    if s.est:
        ax.plot(*zip(*s.est, strict=True), color="#1f5fd6", lw=1.0, ls="--", label="estimated path")
    for marker in site.markers.values():
        ax.plot(marker.x, marker.y, "s", ms=3, color="#2a9d2a")
    misses = s.near_misses()
    if misses:
        ax.scatter([m[1] for m in misses], [m[2] for m in misses], s=60, facecolors="none",
                   edgecolors="#d62728", lw=1.5, label=f"near-miss (< {NEAR_MISS_M:.2f} m)")
    if collisions:
        ax.scatter([c["x"] for c in collisions], [c["y"] for c in collisions], s=90, marker="X",
                   color="#b00000", label="collision")
    ax.set_xlim(0, width)
    ax.set_ylim(height, 0)
    ax.set_aspect("equal")
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.legend(loc="lower left", fontsize=7, framealpha=0.9)
    ax.set_title(f"{site.name}: the run on the plan")
    return _png(fig)


def over_time(s: Series) -> bytes:
    """Localisation error, speed, battery and clearance, stacked on one time axis."""
    fig, axes = plt.subplots(4, 1, figsize=(9.0, 8.5), sharex=True)
    err, spd, bat, clr = axes
    err.plot(s.t, s.error, color="#1f5fd6")
    err.set_ylabel("localisation\nerror, m")
    spd.plot(s.t, s.speed, color="#e67e00")
    spd.set_ylabel("true speed,\nm/s")
    bat.plot(s.t, s.battery, color="#2a9d2a")
    bat.set_ylabel("battery, %")
    clr.plot(s.t, s.clearance, color="#555555", label="smallest gap so far")
    clr.plot(s.t, s.nearest_person, color="#d62728", lw=0.8, label="nearest person")
    clr.axhline(NEAR_MISS_M, color="#d62728", ls=":", lw=0.8)
    clr.set_ylim(0, 2.0)  # farther than 2 m is no matter of safety
    clr.set_ylabel("clearance, m")
    clr.set_xlabel("time, s")
    clr.legend(loc="upper right", fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    return _png(fig)


def timeline(s: Series) -> bytes:
    """The mission's states over time, each stretch labelled with its order."""
    fig, ax = plt.subplots(figsize=(9.0, 1.9))
    start = 0
    for i in range(1, len(s.t) + 1):
        if i == len(s.t) or s.state[i] != s.state[start] or s.order[i] != s.order[start]:
            t0, t1 = s.t[start], s.t[i - 1]
            colour = _STATE_COLOURS.get(s.state[start], "#999999")
            ax.broken_barh([(t0, max(t1 - t0, 0.1))], (0, 1), color=colour)
            if t1 - t0 > 0.09 * max(s.t[-1], 1.0):
                label = s.state[start].replace("_", " ").lower()
                ax.text((t0 + t1) / 2, 0.5, label, ha="center", va="center", fontsize=7)
            start = i
    ax.set_yticks([])
    ax.set_xlabel("time, s")
    ax.set_xlim(0, max(s.t[-1], 1.0) if s.t else 1.0)
    ax.set_title("mission state", fontsize=9)
    return _png(fig)
