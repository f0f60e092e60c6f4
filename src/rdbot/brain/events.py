"""What the pilot and its obstacle guard report: navigation events, each with a detail for people."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class NavEvent(enum.StrEnum):
    """A navigation event; `ALERTS` are the ones staff must hear about."""

    PLANNED = "planned"  # a new path to the destination
    NO_PATH = "no_path"  # the destination cannot be reached from here: holding, retrying
    OBSTACLE = "obstacle"  # stopped before an obstacle, waiting for it to move
    CLEARED = "cleared"  # it moved away during the wait: drive on
    EVADING = "evading"  # still blocked after the wait: pivoting toward the freer side
    EVADED = "evaded"  # the evasion is done: replan from the new pose
    HOLDING = "holding"  # too many evasions without progress: holding until the way clears
    RESUMED = "resumed"  # the way cleared during the hold: drive on
    REACHED = "reached"  # at the goal by odometry: looking for the destination marker
    ARRIVED = "arrived"  # the destination marker confirmed the arrival
    NO_MARKER = "no_marker"  # at the goal by odometry, but the marker was not seen


ALERTS = frozenset(
    {NavEvent.NO_PATH, NavEvent.OBSTACLE, NavEvent.EVADING, NavEvent.HOLDING, NavEvent.NO_MARKER}
)


@dataclass(frozen=True, slots=True)
class NavNotice:
    """One navigation event and its explanation."""

    event: NavEvent
    detail: str

    @property
    def alert(self) -> bool:
        """Whether staff are alerted."""
        return self.event in ALERTS
