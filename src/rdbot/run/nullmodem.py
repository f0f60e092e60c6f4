"""A null-modem without hardware: two pseudo-terminals whose masters are relayed, like `socat pty pty`.

    with NullModem() as cable:
        brain = SerialLink.open(cable.paths[0])   # or `rdbot brain --serial PATH_A`
        base = SerialLink.open(cable.paths[1])    # or `rdbot base --serial PATH_B`

Each end is a real tty (raw, any baud accepted) that a serial program opens as it would a UART;
what is written to one end is read from the other, every byte value unchanged, both ways. A
relay thread moves the bytes with `select`. A reader that is merely slow loses nothing: up to
`max_backlog` bytes wait for it, then the writer waits too. A reader that stops reading (a hung or
absent program) is treated as a real line would: after `stall_s` without taking a byte, what
waits for it is dropped and counted, so the writer on the other end never hangs on it.

For fault injection (`rdbot scenario soak`): `cut = True` pulls the wire (what either end writes
is read and lost, `cut_bytes` counts it), `inject(end, data)` puts line noise into one end's input,
and two taps watch the wire: `sent(end, data)` sees what an end wrote (cut or not), `delivered(end,
data)` what was written into an end for its program to read (noise included), in that order.
"""

from __future__ import annotations

import contextlib
import os
import select
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Self

_CHUNK = 4096


@dataclass(slots=True)
class _End:
    """One pseudo-terminal: its master (relayed) and its slave (held open so the node stays usable)."""

    master: int
    slave: int
    path: str
    backlog: bytearray  # bytes read from the other end, waiting to be written into this one
    drained_at: float = 0.0  # when this end last took bytes (or its backlog was last empty)


def _open_end() -> _End:
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return _End(master, slave, os.ttyname(slave), bytearray())


class NullModem:
    """Two linked pseudo-terminals and the relay between them; use as a context manager.

    `links`, if given, are two symlink paths made to point at the ends (e.g. /tmp/ttyV0, /tmp/ttyV1)
    and removed on close. `dropped` counts bytes lost because nobody read them, `relayed` the others.
    `sent` and `delivered`, if given, are called from the relay thread with (end, bytes): each
    chunk end 0 or 1 wrote, and each chunk written into end 0 or 1 (a chunk is delivered only
    after the chunks sent before it have been seen).
    """

    def __init__(
        self,
        links: tuple[str | Path, str | Path] | None = None,
        *,
        max_backlog: int = 65536,
        stall_s: float = 1.0,
        sent: Callable[[int, bytes], None] | None = None,
        delivered: Callable[[int, bytes], None] | None = None,
    ) -> None:
        if max_backlog <= 0:
            raise ValueError(f"max_backlog must be a positive number of bytes, got {max_backlog}")
        if not stall_s > 0:
            raise ValueError(f"stall_s must be a positive number of seconds, got {stall_s}")
        self._max_backlog = max_backlog
        self._stall_s = stall_s
        self._ends = (_open_end(), _open_end())
        self._wake_r, self._wake_w = os.pipe()
        self._links: tuple[Path, ...] = ()
        self._thread: threading.Thread | None = None
        self._stop = False
        self._sent, self._delivered = sent, delivered
        self._noise: list[tuple[int, bytes]] = []
        self._noise_lock = threading.Lock()
        self.cut = False
        self.cut_bytes = 0
        self.dropped = 0
        self.relayed = 0
        if links is not None:
            self._make_links(tuple(Path(p) for p in links))

    @property
    def paths(self) -> tuple[str, str]:
        """The two device paths (the symlinks when `links` was given)."""
        if self._links:
            return str(self._links[0]), str(self._links[1])
        return self._ends[0].path, self._ends[1].path

    def _make_links(self, links: tuple[Path, ...]) -> None:
        for link, end in zip(links, self._ends, strict=True):
            if link.is_symlink():
                link.unlink()  # a stale link of an earlier run
            elif link.exists():
                self.close()
                raise FileExistsError(f"{link} exists and is not a symlink: choose another --link path")
            link.symlink_to(end.path)
        self._links = links

    def start(self) -> Self:
        """Start relaying in a background thread."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._relay, name="null-modem", daemon=True)
            self._thread.start()
        return self

    def wait(self) -> None:
        """Block until the relay stops (it runs until `close`)."""
        if self._thread is not None:
            self._thread.join()

    def inject(self, end: int, data: bytes) -> None:
        """Line noise: `data` reaches end `end` (0 or 1) as if the other end had sent it (not while cut)."""
        with self._noise_lock:
            self._noise.append((end, data))
        with contextlib.suppress(OSError):
            os.write(self._wake_w, b"n")

    def close(self) -> None:
        """Stop the relay and close both pseudo-terminals (idempotent); the device nodes disappear."""
        if self._stop:
            return
        self._stop = True
        with contextlib.suppress(OSError):
            os.write(self._wake_w, b"x")
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        for link in self._links:
            with contextlib.suppress(OSError):
                link.unlink()
        for fd in (self._wake_r, self._wake_w, *(f for e in self._ends for f in (e.master, e.slave))):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    # -- the relay -------------------------------------------------------------------------------

    def _relay(self) -> None:
        a, b = self._ends
        while not self._stop:
            room = [(src, sink) for src, sink in ((a, b), (b, a)) if len(sink.backlog) < self._max_backlog]
            readers = [src.master for src, _sink in room]
            writers = [e.master for e in (a, b) if e.backlog]
            timeout = self._stall_s / 4 if writers else None
            readable, writable, _ = select.select([*readers, self._wake_r], writers, [], timeout)
            if self._wake_r in readable:
                os.read(self._wake_r, _CHUNK)
                if self._stop:
                    return
                self._take_noise()
            now = time.monotonic()
            for source, sink in ((a, b), (b, a)):
                if source.master in readable:
                    self._take(source, sink, now)
            for end in (a, b):
                if end.backlog:
                    self._give(end, now)

    def _take_noise(self) -> None:
        with self._noise_lock:
            noise, self._noise = self._noise, []
        for end, data in noise:
            if not self.cut:
                sink = self._ends[end]
                if not sink.backlog:
                    sink.drained_at = time.monotonic()
                sink.backlog += data

    def _take(self, source: _End, sink: _End, now: float) -> None:
        """Read what a program wrote into `source` and queue it for `sink` (or lose it while cut)."""
        try:
            data = os.read(source.master, min(_CHUNK, self._max_backlog - len(sink.backlog)))
        except OSError:  # EAGAIN, or EIO (cannot happen while we hold the slave): never let the relay die
            return
        if self._sent is not None:
            self._sent(self._ends.index(source), data)
        if self.cut:
            self.cut_bytes += len(data) + len(sink.backlog)
            sink.backlog.clear()
            return
        if not sink.backlog:
            sink.drained_at = now
        sink.backlog += data

    def _give(self, end: _End, now: float) -> None:
        """Write what `end`'s program takes now; drop its backlog if it has taken nothing for `stall_s`."""
        try:
            written = os.write(end.master, end.backlog)
        except OSError:  # EAGAIN: its input queue is full
            written = 0
        if written:
            if self._delivered is not None:
                self._delivered(self._ends.index(end), bytes(end.backlog[:written]))
            del end.backlog[:written]
            end.drained_at = now
            self.relayed += written
        elif now - end.drained_at >= self._stall_s:
            self.dropped += len(end.backlog)
            end.backlog.clear()
