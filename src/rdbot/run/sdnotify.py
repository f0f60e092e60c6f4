"""systemd's notify protocol (READY=1, WATCHDOG=1) over $NOTIFY_SOCKET, with the standard library only."""

from __future__ import annotations

import contextlib
import os
import socket


class Notifier:
    """Sends sd_notify datagrams when the service runs under systemd; does nothing otherwise."""

    def __init__(self, address: str | None = None) -> None:
        address = address if address is not None else os.environ.get("NOTIFY_SOCKET", "")
        self._address = "\0" + address[1:] if address.startswith("@") else address
        self._socket: socket.socket | None = None
        if self._address:
            self._socket = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
            self._socket.setblocking(False)  # a systemd that stops reading must not stall the supervisor

    @property
    def enabled(self) -> bool:
        """Whether a notify socket was given (the process runs under a Type=notify unit)."""
        return self._socket is not None

    def notify(self, *fields: str) -> None:
        """Send `fields` (e.g. "READY=1", "STATUS=driving") as one datagram; errors are ignored."""
        if self._socket is None:
            return
        with contextlib.suppress(OSError):  # systemd went away: nothing to do from inside
            self._socket.sendto("\n".join(fields).encode(), self._address)

    def ready(self, status: str = "") -> None:
        """Tell systemd that start-up is complete."""
        self.notify("READY=1", *((f"STATUS={status}",) if status else ()))

    def watchdog(self) -> None:
        """Feed systemd's watchdog (WatchdogSec= in the unit)."""
        self.notify("WATCHDOG=1")

    def close(self) -> None:
        """Release the socket."""
        if self._socket is not None:
            self._socket.close()
            self._socket = None


def watchdog_interval_s() -> float | None:
    """Half of systemd's WATCHDOG_USEC for this process, the recommended feeding period, or None."""
    usec = os.environ.get("WATCHDOG_USEC")
    pid = os.environ.get("WATCHDOG_PID")
    if not usec or (pid and pid != str(os.getpid())):
        return None
    try:
        return int(usec) / 2e6
    except ValueError:
        return None
