"""map.bin (SPEC §3): the exact byte layout, round trips of any size, clear errors for broken files."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rdbot.nav import MapFormatError, read_map, write_map
from rdbot.nav.mapbin import decode_map, encode_map


def test_layout_is_width_height_then_msb_first_rows():
    walls = np.zeros((2, 10), dtype=bool)
    walls[0, 0] = walls[0, 9] = True  # first and last pixel of the top row
    walls[1, 7] = True
    data = encode_map(walls)
    assert data[:8] == struct.pack("<II", 10, 2)
    assert data[8:] == bytes([0b1000_0000, 0b0100_0000, 0b0000_0001, 0b0000_0000])


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 40), st.integers(1, 41))))
def test_round_trip_keeps_every_pixel_whatever_the_width(walls):
    back = decode_map(encode_map(walls))
    assert back.dtype == np.bool_
    assert back.shape == walls.shape
    assert np.array_equal(back, walls)


def test_file_round_trip_with_odd_width(tmp_path):
    walls = np.random.default_rng(3).random((37, 23)) < 0.3
    path = tmp_path / "map.bin"
    write_map(path, walls)
    assert path.stat().st_size == 8 + 37 * 3
    assert np.array_equal(read_map(path), walls)


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (b"", ["0 bytes", "header"]),
        (b"\x05\x00\x00", ["3 bytes", "header"]),
        (struct.pack("<II", 0, 4), ["0 x 4", "above 0"]),
        (struct.pack("<II", 9, 3) + bytes(5), ["13 bytes", "short", "3 rows x 2 bytes = 14 bytes"]),
        (struct.pack("<II", 8, 2) + bytes(3), ["11 bytes", "too long", "= 10 bytes"]),
    ],
)
def test_malformed_bytes_say_what_is_wrong(data, words):
    with pytest.raises(MapFormatError) as caught:
        decode_map(data, source="plan.bin")
    message = str(caught.value)
    assert message.startswith("plan.bin: ")
    for word in words:
        assert word in message


def test_truncated_file_names_the_file(tmp_path):
    path = tmp_path / "map.bin"
    path.write_bytes(encode_map(np.ones((20, 20), dtype=bool))[:-7])
    with pytest.raises(MapFormatError, match=r"map\.bin: 61 bytes, short: a 20 x 20 map is .* = 68 bytes"):
        read_map(path)


def test_map_format_error_is_a_value_error():
    assert issubclass(MapFormatError, ValueError)


@pytest.mark.parametrize(
    ("walls", "words"),
    [
        (np.zeros((3, 3), dtype=np.uint8), "boolean"),
        (np.zeros(5, dtype=bool), "2-D"),
        (np.zeros((0, 4), dtype=bool), "2-D"),
    ],
)
def test_encoding_refuses_what_is_not_a_wall_raster(walls, words):
    with pytest.raises(ValueError, match=words):
        encode_map(walls)
