"""Reading a recording back: every record in file order, up to the damage of a cut or corrupt file.

A recording cut by a power loss has no summary and ends mid-chunk; `read` takes what is whole
before the damage and says where it stopped in `Recording.damage` (one line, for a warning),
never a traceback. A file that is not an MCAP at all is a `RecordingError`.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader


class RecordingError(ValueError):
    """Not a recording that can be read at all (missing, not MCAP)."""


@dataclass(frozen=True, slots=True)
class Entry:
    """One message: its topic, log time (ns) and encoded bytes."""

    topic: str
    log_time: int
    data: bytes


@dataclass(frozen=True, slots=True)
class Topic:
    """A channel as the recording declares it."""

    topic: str
    encoding: str
    schema_name: str
    schema_encoding: str
    schema: bytes


@dataclass(slots=True)
class Recording:
    """What was read: metadata by name, topics, messages in file order, and any damage."""

    path: Path
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    topics: dict[str, Topic] = field(default_factory=dict)
    entries: list[Entry] = field(default_factory=list)
    damage: str | None = None

    def json(self, topic: str) -> Iterator[tuple[int, dict[str, Any]]]:
        """(log time, message) of a JSON topic, in file order."""
        for entry in self.entries:
            if entry.topic == topic:
                yield entry.log_time, json.loads(entry.data)

    def count(self, topic: str) -> int:
        """How many messages `topic` has."""
        return sum(1 for entry in self.entries if entry.topic == topic)


def read(path: Path, topics: Collection[str] | None = None) -> Recording:
    """Read `path` (only the messages of `topics`, if given); RecordingError if it is no MCAP file."""
    recording = Recording(path)
    channels: dict[int, str] = {}
    schemas: dict[int, Schema] = {}
    try:
        file = open(path, "rb")  # noqa: SIM115 - closed below, after reading up to the damage
    except OSError as exc:
        raise RecordingError(f"cannot read recording {path}: {exc.strerror or exc}") from None
    with file:
        if file.read(8) != b"\x89MCAP0\r\n":
            raise RecordingError(f"{path} is not an MCAP recording (it does not start with the MCAP magic)")
        file.seek(0)
        try:
            for record in StreamReader(file, skip_magic=False, validate_crcs=True).records:
                if isinstance(record, Message):
                    topic = channels.get(record.channel_id)
                    if topic is not None and (topics is None or topic in topics):
                        recording.entries.append(Entry(topic, record.log_time, record.data))
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel) and record.id not in channels:
                    channels[record.id] = record.topic
                    schema = schemas.get(record.schema_id)
                    recording.topics[record.topic] = Topic(
                        record.topic, record.message_encoding, schema.name if schema else "",
                        schema.encoding if schema else "", schema.data if schema else b"")
                elif isinstance(record, Metadata):
                    recording.metadata.setdefault(record.name, dict(record.metadata))
        except Exception as exc:  # a cut or corrupt file: keep what came before the damage
            where = file.tell()
            why = f"{type(exc).__name__}: {exc}".strip().rstrip(":")
            recording.damage = (f"{path} is damaged at byte {where:,} ({why}): read the "
                                f"{len(recording.entries):,} messages before it")
    return recording
