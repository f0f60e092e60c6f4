"""The WebSocket hub: fans the brain's messages out to every dashboard allowed to see them."""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading
from collections.abc import Iterator, Mapping
from typing import Any

from rdbot.vocab import Actor, Message

MAX_PENDING = 512
TOO_SLOW = 1013  # WebSocket close code: try again later
REPLIES = frozenset({"error", "robot_busy"})
"""The brain's refusals of a request: the web answers them to the requester alone (HTTP or its socket)."""


def encode(action: str, data: Mapping[str, Any]) -> str:
    """The wire form of a dashboard message: one JSON object whose `action` names it (SPEC §5)."""
    return json.dumps({**data, "action": action}, separators=(",", ":"), default=str)


class Client:
    """One open dashboard socket: who is behind it and the text frames waiting to be sent.

    `None` in the outbox means "close the socket" with `close_code` and `close_reason`. A client
    that falls `MAX_PENDING` frames behind is closed that way: a stalled tablet must not hold
    the robot's messages for everyone else.
    """

    def __init__(self, actor: Actor, token: str | None):
        self.actor = actor
        self.token = token
        self.outbox: asyncio.Queue[str | None] = asyncio.Queue(MAX_PENDING + 1)
        self.close_code = TOO_SLOW
        self.close_reason = "fell too far behind"

    def push(self, frame: str) -> None:
        """Queue `frame` for sending, or close the client if it has fallen too far behind."""
        if self.outbox.qsize() < MAX_PENDING:
            self.outbox.put_nowait(frame)
        else:
            self.end(TOO_SLOW, "fell too far behind")

    def end(self, code: int, reason: str, *, after_pending: bool = False) -> None:
        """Close the socket with `code` and `reason`: at once (dropping what waits), or `after_pending`."""
        if not after_pending or self.outbox.full():
            while not self.outbox.empty():
                self.outbox.get_nowait()
        self.close_code, self.close_reason = code, reason
        self.outbox.put_nowait(None)


class Hub:
    """The open sockets; `publish` may be called from the event loop's thread or from any other."""

    def __init__(self) -> None:
        self._clients: set[Client] = set()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._loop_thread: int | None = None
        self._refusals: list[Message] | None = None

    def bind(self, loop: asyncio.AbstractEventLoop) -> None:
        """Remember the loop the sockets live on (called at the app's start)."""
        self._loop = loop
        self._loop_thread = threading.get_ident()

    @property
    def clients(self) -> frozenset[Client]:
        """The sockets open now."""
        return frozenset(self._clients)

    def join(self, actor: Actor, token: str | None) -> Client:
        """A new socket for `actor` (authenticated by `token`, None for a system client)."""
        client = Client(actor, token)
        self._clients.add(client)
        return client

    @contextlib.contextmanager
    def refusals(self) -> Iterator[list[Message]]:
        """The refusals (`REPLIES`) published meanwhile, for the caller to answer its requester with."""
        outer, self._refusals = self._refusals, []
        try:
            yield self._refusals
        finally:
            self._refusals = outer

    def leave(self, client: Client) -> None:
        """Forget a closed socket."""
        self._clients.discard(client)

    def publish(self, message: Message) -> None:
        """Send `message` to every socket whose actor may see it (Message.visible_to); refusals to none."""
        loop = self._loop
        if loop is None or loop.is_closed():
            return  # the app is not serving: no socket can be open
        if threading.get_ident() == self._loop_thread:
            self._deliver(message)
        else:
            loop.call_soon_threadsafe(self._deliver, message)

    def _deliver(self, message: Message) -> None:
        if message.action in REPLIES:
            if self._refusals is not None:
                self._refusals.append(message)
            return
        frame = None
        for client in tuple(self._clients):
            if message.visible_to(client.actor):
                frame = frame or encode(message.action, message.data)
                client.push(frame)
