"""map.bin, the floor plan's wall raster (SPEC §3): uint32 LE width and height, then MSB-first rows."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

HEADER_BYTES = 8
"""Width and height, two little-endian uint32."""

_HEADER = struct.Struct("<II")


class MapFormatError(ValueError):
    """The bytes are not a map.bin; the message says what is wrong and what was expected."""


def row_bytes(width: int) -> int:
    """Bytes per row of a map `width` pixels wide: ceil(width / 8)."""
    return (width + 7) // 8


def encode_map(walls: np.ndarray) -> bytes:
    """`walls` (2-D bool, True = wall, row 0 at the top) as map.bin bytes."""
    walls = np.asarray(walls)
    if walls.ndim != 2 or walls.size == 0:
        raise ValueError(f"walls: expected a non-empty 2-D array (height, width), got shape {walls.shape}")
    if walls.dtype != np.bool_:
        raise ValueError(f"walls: expected a boolean array (True = wall), got dtype {walls.dtype}")
    height, width = walls.shape
    return _HEADER.pack(width, height) + np.packbits(walls, axis=1, bitorder="big").tobytes()


def decode_map(data: bytes, source: str = "map.bin") -> np.ndarray:
    """The wall raster held in map.bin bytes: bool, shape (height, width), True = wall, row 0 at the top.

    `source` names the bytes in error messages (a file name, usually).
    """
    if len(data) < HEADER_BYTES:
        raise MapFormatError(
            f"{source}: {len(data)} bytes, too short for the {HEADER_BYTES}-byte header "
            "(uint32 width, uint32 height): is this a map.bin?"
        )
    width, height = _HEADER.unpack_from(data)
    if width == 0 or height == 0:
        raise MapFormatError(f"{source}: the header says {width} x {height} pixels; a map needs both above 0")
    stride = row_bytes(width)
    expected = HEADER_BYTES + height * stride
    if len(data) != expected:
        kind = "short" if len(data) < expected else "too long"
        raise MapFormatError(
            f"{source}: {len(data)} bytes, {kind}: a {width} x {height} map is {HEADER_BYTES} + "
            f"{height} rows x {stride} bytes = {expected} bytes; the file is truncated or its header is wrong"
        )
    rows = np.frombuffer(data, dtype=np.uint8, offset=HEADER_BYTES).reshape(height, stride)
    return np.unpackbits(rows, axis=1, count=width, bitorder="big").view(np.bool_)


def read_map(path: str | Path) -> np.ndarray:
    """The wall raster of the map.bin at `path` (see `decode_map`)."""
    path = Path(path)
    return decode_map(path.read_bytes(), source=str(path))


def write_map(path: str | Path, walls: np.ndarray) -> None:
    """Write `walls` (2-D bool, True = wall) to `path` as map.bin."""
    Path(path).write_bytes(encode_map(walls))
