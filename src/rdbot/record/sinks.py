"""Where a recording goes: one MCAP file, or a folder of rotating files that never fills the disk.

A sink opens MCAP writers on the recording's Foxglove context and is checked every second of
the recording's clock (`check`). With `flush`, each check closes the chunk being written, so a
power loss (or the supervisor's SIGKILL) costs at most that second: the rest reads back. The
rotating one starts a new file when the current one is too big or too old,
deletes the oldest files to stay within its budget, and raises `DiskFull` when even then the
disk would run short - the recorder then stops recording and alerts staff.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import foxglove

MB = 1_000_000
ZSTD_LEVEL = 1  # as small as the default level on a recording's messages, and cheaper to write
ROTATION = "rotation"  # metadata of a rotating recording's file: its number, 1 for the brain's first


class DiskFull(OSError):
    """The disk has too little room left to go on recording."""


class Sink(Protocol):
    """An MCAP destination of a recording context."""

    def open(self, context: foxglove.Context, metadata: dict[str, dict[str, str]]) -> None: ...

    def check(self) -> bool:
        """Rotate or refuse as needed; True if a new file was started (it needs the static topics)."""
        ...

    def close(self) -> None: ...


def _free(folder: Path) -> int:
    return shutil.disk_usage(folder).free


def _start(path: Path, context: foxglove.Context, metadata: dict[str, dict[str, str]]) -> foxglove.MCAPWriter:
    options = foxglove.mcap.MCAPWriteOptions(compression_level=ZSTD_LEVEL)
    writer = foxglove.open_mcap(path, allow_overwrite=True, context=context, writer_options=options)
    for name, values in metadata.items():
        writer.write_metadata(name, values)
    return writer


class FileSink:
    """One MCAP file; recording stops (DiskFull) when the disk has less than `min_free_bytes` left."""

    def __init__(self, path: Path, *, min_free_bytes: int = 50 * MB, flush: bool = False) -> None:
        self.path = path
        self._min_free = min_free_bytes
        self._flush = flush
        self._writer: foxglove.MCAPWriter | None = None

    def open(self, context: foxglove.Context, metadata: dict[str, dict[str, str]]) -> None:
        """Create (or overwrite) the file."""
        self._writer = _start(self.path, context, metadata)

    def check(self) -> bool:
        """Raise DiskFull when the disk runs short."""
        free = _free(self.path.parent)
        if free < self._min_free:
            raise DiskFull(f"only {free // MB} MB left on the disk of {self.path} "
                           f"(recording needs {self._min_free // MB} MB free)")
        if self._flush and self._writer is not None:
            self._writer.flush()
        return False

    def close(self) -> None:
        """Finish the file (its summary and index)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None


@dataclass(frozen=True, slots=True)
class Limits:
    """A rotating recording's bounds: per file, for the whole folder, and the room kept free."""

    file_bytes: int = 100 * MB
    file_s: float = 3600.0
    total_bytes: int = 2_000 * MB
    min_free_bytes: int = 500 * MB

    def __post_init__(self) -> None:
        for name in ("file_bytes", "file_s", "total_bytes"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.file_bytes > self.total_bytes:
            raise ValueError(
                f"file_bytes ({self.file_bytes}) must not exceed total_bytes ({self.total_bytes})")
        if self.min_free_bytes < 0:
            raise ValueError(f"min_free_bytes must be 0 or more, got {self.min_free_bytes}")


class RotatingSink:
    """Files `rdbot-<UTC time>-<n>.mcap` in `folder`, a new one per `limits.file_bytes` or `file_s`.

    Before each new file the oldest recordings go until the folder holds at most
    `total_bytes` and the disk keeps `min_free_bytes`; if deleting every old file is not
    enough, DiskFull.
    """

    PATTERN = "rdbot-*.mcap"

    def __init__(self, folder: Path, limits: Limits | None = None, *, flush: bool = True,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.folder = folder
        self._flush = flush
        self.limits = limits or Limits()
        self._clock = clock
        self._context: foxglove.Context | None = None
        self._metadata: dict[str, dict[str, str]] = {}
        self._writer: foxglove.MCAPWriter | None = None
        self.current: Path | None = None
        self._opened_at = 0.0
        self._seq = 0
        self.deleted: list[Path] = []

    def open(self, context: foxglove.Context, metadata: dict[str, dict[str, str]]) -> None:
        """Start the first file."""
        self.folder.mkdir(parents=True, exist_ok=True)
        self._context, self._metadata = context, metadata
        self._next_file()

    def files(self) -> list[Path]:
        """The recordings in the folder, oldest first."""
        return sorted(self.folder.glob(self.PATTERN), key=lambda p: (p.stat().st_mtime, p.name))

    def check(self) -> bool:
        """Start a new file if the current one is full or old; True if one was started."""
        if self.current is None:
            return False
        size = self.current.stat().st_size if self.current.exists() else 0
        fresh = size < self.limits.file_bytes and self._clock() - self._opened_at < self.limits.file_s
        if fresh and _free(self.folder) >= self.limits.min_free_bytes:
            if self._flush and self._writer is not None:
                self._writer.flush()
            return False
        self._next_file()
        return True

    def _next_file(self) -> None:
        assert self._context is not None
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        self._prune(keep_room_for=self.limits.file_bytes)
        self._seq += 1
        name = time.strftime("rdbot-%Y%m%dT%H%M%SZ", time.gmtime()) + f"-{self._seq:04d}.mcap"
        self.current = self.folder / name
        rotation = {ROTATION: {"file": str(self._seq)}}
        self._writer = _start(self.current, self._context, self._metadata | rotation)
        self._opened_at = self._clock()

    def _prune(self, keep_room_for: int) -> None:
        """Delete the oldest files until the budget and the free-space reserve both hold."""
        limits = self.limits
        files = self.files()
        total = sum(p.stat().st_size for p in files)
        while files and (total + keep_room_for > limits.total_bytes
                         or _free(self.folder) < limits.min_free_bytes + keep_room_for):
            oldest = files.pop(0)
            total -= oldest.stat().st_size
            oldest.unlink(missing_ok=True)
            self.deleted.append(oldest)
        free = _free(self.folder)
        if free < limits.min_free_bytes + keep_room_for:
            raise DiskFull(f"only {free // MB} MB left on the disk of {self.folder}, every older recording "
                           f"deleted (recording keeps {limits.min_free_bytes // MB} MB free)")

    def close(self) -> None:
        """Finish the current file."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
