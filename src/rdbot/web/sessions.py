"""Log-in sessions (random tokens with an expiry) and the log-in rate limiter; time is passed in."""

from __future__ import annotations

import contextlib
import secrets
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from rdbot.vocab import Actor

_SWEEP_ABOVE = 4096  # keys remembered before the expired ones are swept out


@dataclass(frozen=True, slots=True)
class Session:
    """An authenticated actor and when their token stops working (seconds, the caller's clock)."""

    token: str
    actor: Actor
    expires_at: float


class Sessions:
    """Tokens from `secrets`, each valid for `ttl_s` seconds after log-in; held in memory."""

    def __init__(self, ttl_s: float = 12 * 3600.0):
        self._ttl_s = ttl_s
        self._by_token: dict[str, Session] = {}

    def open(self, actor: Actor, now: float) -> Session:
        """A new session for `actor` (forgetting the expired ones)."""
        self._by_token = {t: s for t, s in self._by_token.items() if s.expires_at > now}
        session = Session(secrets.token_urlsafe(32), actor, now + self._ttl_s)
        self._by_token[session.token] = session
        return session

    def get(self, token: str, now: float) -> Session | None:
        """The live session of `token`, or None if unknown or expired."""
        session = self._by_token.get(token)
        if session is None or session.expires_at <= now:
            return None
        return session

    def close(self, token: str) -> None:
        """Log out: the token stops working at once."""
        self._by_token.pop(token, None)


class LoginLimiter:
    """At most `max_failures` failed log-ins per key (a client, an account) in any `window_s` seconds.

    Keys are strings such as "client:10.0.0.7" and "staff:admin". Once a key has failed
    `max_failures` times in the window, log-ins for it are refused until the oldest failure leaves
    the window; a successful log-in clears the account's failures (not the client's). The web
    counts each attempt before checking it (`reserve`) and takes the count back on success
    (`release`), so parallel attempts cannot pass while earlier ones are still being checked.
    """

    def __init__(self, max_failures: int = 5, window_s: float = 300.0):
        self._max = max_failures
        self._window_s = window_s
        self._failures: dict[str, deque[float]] = {}

    def retry_after(self, keys: Iterable[str], now: float) -> float | None:
        """Seconds to wait before any of `keys` may try again, or None if all may try now."""
        waits = []
        for key in keys:
            times = self._recent(key, now)
            if len(times) >= self._max:
                waits.append(times[-self._max] + self._window_s - now)
        return max(waits) if waits else None

    def reserve(self, keys: Sequence[str], now: float) -> float | None:
        """Count an attempt as failed before it is checked, or say how long to wait (nothing counted).

        A burst of parallel attempts is thus counted as it arrives, not when each check ends: the
        sixth of a burst is refused before its hash runs. `release` takes the count back.
        """
        wait = self.retry_after(keys, now)
        if wait is None:
            self.failed(keys, now)
        return wait

    def release(self, keys: Sequence[str], at: float) -> None:
        """Take back the attempt `reserve(keys, at)` counted (it succeeded, or was never checked)."""
        for key in keys:
            times = self._failures.get(key)
            if times is not None:
                with contextlib.suppress(ValueError):
                    times.remove(at)
                if not times:
                    del self._failures[key]

    def failed(self, keys: Iterable[str], now: float) -> None:
        """Count one failed log-in against every key."""
        if len(self._failures) > _SWEEP_ABOVE:
            for stale in list(self._failures):
                self._recent(stale, now)
        for key in keys:
            self._failures.setdefault(key, deque()).append(now)

    def succeeded(self, key: str) -> None:
        """Forget `key`'s failures (the account logged in with the right secret)."""
        self._failures.pop(key, None)

    def _recent(self, key: str, now: float) -> deque[float]:
        times = self._failures.get(key)
        if times is None:
            return deque()
        while times and times[0] <= now - self._window_s:
            times.popleft()
        if not times:
            del self._failures[key]
        return times
