"""A capture of the serial line decoded (`rdbot wire decode`): hex text or raw bytes, one record per
packet in stream order, and a summary of what the decoders dropped.

    data, form = capture_bytes(raw, "auto")          # CaptureError for text that is not hex
    records, summary = decode_capture(data, "both", form)
"""

from __future__ import annotations

import bisect
import dataclasses
import re
from typing import TYPE_CHECKING

from rdbot.protocol.decoder import Decoder
from rdbot.protocol.packets import (
    CHECKED_COMMAND_SIZE,
    COMMAND_SIZE,
    TELEMETRY_SIZE,
    Action,
    Command,
    Event,
    Form,
    Telemetry,
)

if TYPE_CHECKING:
    from rdbot.protocol.batch import Batch

_HEX_DIGITS = frozenset(b"0123456789abcdefABCDEF")
_HEX_TEXT = _HEX_DIGITS | frozenset(b" \t\r\n")
_TEXT = frozenset(range(0x20, 0x7F)) | frozenset(b"\t\r\n")
_TEXT_SHARE = 0.95  # a capture this much printable, with hex digits and spaces, was meant as hex text
_TOKEN = re.compile(rb"\S+")
_FORMS = (str(Form.SEED), str(Form.CHECKED))  # by `Batch.checked`
_ENUM_NAMES = {"event": tuple(e.name for e in Event), "action": tuple(a.name for a in Action)}  # by value


class CaptureError(ValueError):
    """A capture that cannot be read in the format asked for; the message says where and why."""


class NotHexError(CaptureError):
    """Hex text with a token that is not hex (perhaps a raw capture taken for hex)."""


def capture_bytes(raw: bytes, form: str) -> tuple[bytes, str]:
    """The capture's bytes and its format ("hex" or "raw"): `form`, or with "auto" hex when it reads
    as hex text. NotHexError names a token that is not hex; CaptureError an odd count of digits."""
    if form == "raw" or (form == "auto" and not _looks_like_hex(raw)):
        return raw, "raw"
    for number, line in enumerate(raw.split(b"\n"), start=1):
        for token in _TOKEN.finditer(line):
            if not _HEX_DIGITS.issuperset(token.group()):
                word = token.group().decode("ascii", "backslashreplace")
                raise NotHexError(f"not hex: {word!r} at line {number} column {token.start() + 1}")
    digits = b"".join(raw.split())
    if len(digits) % 2:
        raise CaptureError(f"hex capture has an odd number of digits ({len(digits)}): every byte needs two")
    return bytes.fromhex(digits.decode("ascii")), "hex"


def decode_capture(data: bytes, kind: str, form: str) -> tuple[list[dict[str, object]], dict[str, object]]:
    """The packets of `kind` ("both", "telemetry" or "command") in `data`, one record each in stream
    order, and the summary (`form` is the capture's format). With both, a command found inside the
    bytes of a telemetry packet is a false one: counted, not listed."""
    records: list[tuple[int, dict[str, object]]] = []
    summary: dict[str, object] = {"bytes": len(data), "format": form}
    telemetry_starts: list[int] = []
    if kind in ("both", "telemetry"):
        decoder = Decoder(Telemetry)
        for offset, checked, fields in _located(decoder.feed_batch(data)):
            telemetry_starts.append(offset)
            records.append((offset, {"offset": offset, "packet": "telemetry", "form": _FORMS[checked],
                                     **fields}))
        summary["telemetry"] = {**dataclasses.asdict(decoder.stats), "pending_bytes": decoder.pending}
    if kind in ("both", "command"):
        decoder = Decoder(Command)
        inside = 0
        for offset, checked, fields in _located(decoder.feed_batch(data)):
            if _inside(telemetry_starts, offset, CHECKED_COMMAND_SIZE if checked else COMMAND_SIZE):
                inside += 1
                continue
            records.append((offset, {"offset": offset, "packet": "command", "form": _FORMS[checked],
                                     **fields}))
        summary["command"] = {**dataclasses.asdict(decoder.stats), "pending_bytes": decoder.pending}
        if kind == "both":
            summary["commands_inside_telemetry"] = inside
    records.sort(key=lambda record: record[0])
    return [fields for _, fields in records], summary


def batch_fields(batch: Batch) -> list[dict[str, object]]:
    """Each packet's fields by name, enums as their names (for JSON), read from the batch's columns
    (`Decoder.feed_batch`) without building the packets: one dict a row, in the batch's order."""
    names = [tuple(field.name for field in dataclasses.fields(form)) for form in batch.types]
    columns = []
    for name in batch.names:
        values = batch[name].tolist()
        enum_names = _ENUM_NAMES.get(name)
        columns.append([enum_names[value] for value in values] if enum_names else values)
    return [dict(zip(names[checked], row, strict=True))
            for checked, row in zip(batch.checked.tolist(), zip(*columns, strict=True), strict=True)]


def _located(batch: Batch) -> list[tuple[int, bool, dict[str, object]]]:
    """Each packet of `batch` as its stream offset, whether it is in the checked form, and its fields."""
    return list(zip(batch.offsets.tolist(), batch.checked.tolist(), batch_fields(batch), strict=True))


def _looks_like_hex(raw: bytes) -> bool:
    """Hex digits and whitespace only, or mostly printable text with both (a mistyped hex capture)."""
    if not raw.strip():
        return False
    if _HEX_TEXT.issuperset(raw):
        return True
    printable = sum(byte in _TEXT for byte in raw)
    has_digit = any(byte in _HEX_DIGITS for byte in raw)
    return printable >= _TEXT_SHARE * len(raw) and has_digit and any(byte in b" \t\n" for byte in raw.strip())


def _inside(telemetry_starts: list[int], offset: int, size: int) -> bool:
    """Whether a command of `size` bytes at `offset` lies in the bytes of a telemetry packet (a false one)."""
    index = bisect.bisect_right(telemetry_starts, offset + size - 1)
    return index > 0 and telemetry_starts[index - 1] + TELEMETRY_SIZE > offset
