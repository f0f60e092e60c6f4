"""What the web app's routes and sockets share: the robot, the accounts, sessions, limiter, clock, hub."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from rdbot.vocab import Actor
from rdbot.web.accounts import Accounts
from rdbot.web.hub import Hub
from rdbot.web.limits import HASH_SLOTS
from rdbot.web.service import RobotService
from rdbot.web.sessions import LoginLimiter, Session, Sessions
from rdbot.web.views import is_staff, status_for


@dataclass(slots=True)
class WebContext:
    """One app's state; `clock` is monotonic seconds (sessions and the limiter)."""

    service: RobotService
    accounts: Accounts
    sessions: Sessions
    limiter: LoginLimiter
    clock: Callable[[], float]
    trusted_origins: frozenset[str]
    status_period_s: float
    hub: Hub = field(default_factory=Hub)
    map_png: bytes | None = None
    hash_slots: asyncio.Semaphore = field(default_factory=lambda: asyncio.Semaphore(HASH_SLOTS))

    def session(self, token: str | None) -> Session | None:
        """The live session of `token` (None for none, unknown or expired)."""
        return self.sessions.get(token, self.clock()) if token else None

    def status(self, actor: Actor, snapshot: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """What `actor` may see of the robot now (a patient's code comes from their room's order rows)."""
        snapshot = self.service.snapshot() if snapshot is None else snapshot
        own = () if is_staff(actor) else self.service.orders(room=actor.room)
        return status_for(actor, snapshot, own)
