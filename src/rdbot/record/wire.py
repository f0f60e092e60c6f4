"""`rdbot wire decode` of a recording: the packets of its two wire channels, each with its log time."""

from __future__ import annotations

import base64
import bisect
import dataclasses
import json

from rdbot.protocol import Command, Decoder, Telemetry
from rdbot.protocol.capture import batch_fields
from rdbot.record import topics as t
from rdbot.record.reader import Recording
from rdbot.record.replay import offset_ns

MAGIC = b"\x89MCAP0\r\n"
_STREAMS = {"telemetry": (t.WIRE_TELEMETRY, Telemetry), "command": (t.WIRE_COMMAND, Command)}
TOPICS = frozenset(topic for topic, _ in _STREAMS.values())


def decode_recording(recording: Recording, path: str, kind: str) -> str:
    """One JSON line per packet of the `kind` streams ("both", "telemetry" or "command") of
    `recording` (read from `path`, with at least the `TOPICS`), in time order, then a summary line."""
    zero = offset_ns(recording)
    lines: list[tuple[int, int, str]] = []
    summary: dict[str, object] = {"recording": path, "format": "mcap"}
    for order, (name, (topic, packet_type)) in enumerate(_STREAMS.items()):
        if kind not in ("both", name):
            continue
        starts, times, chunks = [], [], []
        size = 0
        for log_time, message in recording.json(topic):
            data = base64.b64decode(message["data"])
            starts.append(size)
            times.append(log_time)
            chunks.append(data)
            size += len(data)
        decoder = Decoder(packet_type)
        batch = decoder.feed_batch(b"".join(chunks))
        for offset, fields in zip(batch.offsets.tolist(), batch_fields(batch), strict=True):
            at = times[bisect.bisect_right(starts, offset) - 1]
            line = {"time_s": round((at - zero) / 1e9, 6), "offset": offset, "packet": name, **fields}
            lines.append((at, order, json.dumps(line)))
        summary[name] = {**dataclasses.asdict(decoder.stats), "pending_bytes": decoder.pending}
    if recording.damage is not None:
        summary["damage"] = recording.damage
    lines.sort(key=lambda line: line[:2])
    return "\n".join([*(text for _, _, text in lines), json.dumps({"summary": summary})]) + "\n"
