"""A scanned floor plan (PNG, JPEG...) to a wall raster: dark pixels are walls."""

from __future__ import annotations

import numpy as np
from PIL import Image

THRESHOLD = 128
"""Grey levels below this (0 black .. 255 white) are walls."""


def walls_from_image(image: Image.Image, threshold: int = THRESHOLD) -> np.ndarray:
    """The walls of a floor-plan picture: bool, shape (height, width), True where the grey level < threshold.

    Transparent parts count as white paper (floor).
    """
    if isinstance(threshold, bool) or not isinstance(threshold, int) or not 1 <= threshold <= 255:
        raise ValueError(f"threshold must be a grey level from 1 to 255, got {threshold!r}")
    if image.mode in ("RGBA", "LA", "PA") or "transparency" in image.info:
        paper = Image.new("RGBA", image.size, (255, 255, 255, 255))
        image = Image.alpha_composite(paper, image.convert("RGBA"))
    return np.asarray(image.convert("L")) < threshold
