"""The floor plan as a PNG for the dashboard: walls dark on a light floor, downsampled to a screen."""

from __future__ import annotations

import io

import numpy as np

MAX_SIDE_PX = 2000
_WALL = 40
_FLOOR = 250


def map_scale(walls: np.ndarray, max_side: int = MAX_SIDE_PX) -> int:
    """The whole number of map pixels per image pixel that fits the plan within `max_side`."""
    return max(1, -(-max(walls.shape) // max_side))


def render_map_png(walls: np.ndarray, max_side: int = MAX_SIDE_PX) -> bytes:
    """`walls` (True = wall, row 0 at the top) as PNG bytes; a block with any wall pixel stays a wall."""
    from PIL import Image  # on the first request for the map, not at start-up

    if walls.ndim != 2 or walls.size == 0:
        raise ValueError(f"walls: expected a non-empty 2-D array, got shape {walls.shape}")
    k = map_scale(walls, max_side)
    rows, cols = -(-walls.shape[0] // k), -(-walls.shape[1] // k)
    padded = np.zeros((rows * k, cols * k), dtype=bool)
    padded[: walls.shape[0], : walls.shape[1]] = walls
    blocks = padded.reshape(rows, k, cols, k).any(axis=(1, 3))
    pixels = np.where(blocks, _WALL, _FLOOR).astype(np.uint8)
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG", optimize=True)
    return out.getvalue()
