"""Marker-free frames for the false-detection tests: walls, floors, signs with text, solid rectangles,
tiles and noise, drawn with OpenCV from a seed."""

from __future__ import annotations

import cv2
import numpy as np

KINDS = ("wall", "floor", "sign", "plate", "rectangles", "tiles", "noise")
_FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_COMPLEX,
          cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_PLAIN)
_WORDS = ("SORTIE", "EXIT", "F-024", "Radiologie", "NO ENTRY", "B12", "ACCES INTERDIT", "WC", "LIFT 3",
          "Pharmacie", "[#]", "H", "8888", "Urgences", "TOILETTES", "<- 201", "KITCHEN")


def clutter(kind: str, seed: int, width: int = 640, height: int = 480) -> np.ndarray:
    """A BGR frame of the given kind with no ArUco marker in it."""
    rng = np.random.default_rng(seed)
    image = np.full((height, width, 3), rng.integers(120, 235), dtype=np.uint8)
    if kind == "wall":
        image[round(height * rng.uniform(0.4, 0.8)):] = rng.integers(40, 140)
        for _ in range(rng.integers(1, 5)):  # door frames, skirting, pipes
            x, top = int(rng.integers(0, width)), int(rng.integers(0, height // 2))
            cv2.rectangle(image, (x, top), (x + int(rng.integers(4, 80)), height), _colour(rng), -1)
    elif kind == "floor":
        step = int(rng.integers(20, 90))
        for y in range(0, height, step):
            cv2.line(image, (0, y), (width, y + int(rng.integers(-40, 40))), _colour(rng, 0, 90), 2)
    elif kind == "sign":
        for _ in range(rng.integers(1, 6)):
            x, y = int(rng.integers(0, width - 100)), int(rng.integers(30, height - 10))
            text = str(rng.choice(_WORDS))
            font = _FONTS[int(rng.integers(len(_FONTS)))]
            scale = float(rng.uniform(0.6, 3.0))
            (w, h), _ = cv2.getTextSize(text, font, scale, 2)
            cv2.rectangle(image, (x - 8, y - h - 8), (x + w + 8, y + 8), _colour(rng, 180, 255), -1)
            cv2.putText(image, text, (x, y), font, scale, _colour(rng, 0, 60), int(rng.integers(1, 6)))
    elif kind == "plate":  # white text on black plates: a black border round a white pattern
        for _ in range(rng.integers(1, 8)):
            x, y = int(rng.integers(0, width - 60)), int(rng.integers(0, height - 60))
            side = int(rng.integers(24, 160))
            cv2.rectangle(image, (x, y), (x + side, y + side), _colour(rng, 0, 50), -1)
            text = str(rng.choice(_WORDS))[: int(rng.integers(1, 4))]
            font = _FONTS[int(rng.integers(len(_FONTS)))]
            scale = side / 40 * float(rng.uniform(0.4, 1.0))
            cv2.putText(image, text, (x + side // 6, y + side * 3 // 4), font, scale, _colour(rng, 200, 255),
                        max(1, side // 12))
    elif kind == "rectangles":
        for _ in range(rng.integers(1, 12)):
            x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
            w, h = int(rng.integers(15, 200)), int(rng.integers(15, 200))
            cv2.rectangle(image, (x, y), (x + w, y + h), _colour(rng, 0, 70), -1)
            if rng.random() < 0.5:  # a white patch inside: a frame, like a marker's border
                inset = max(3, min(w, h) // int(rng.integers(4, 7)))
                cv2.rectangle(image, (x + inset, y + inset), (x + w - inset, y + h - inset),
                              _colour(rng, 200, 255), -1)
    elif kind == "tiles":
        cell = int(rng.integers(8, 40))
        board = rng.random((height // cell + 1, width // cell + 1)) < 0.5
        tiles = np.kron(board, np.ones((cell, cell)))[:height, :width]
        image[tiles > 0] = rng.integers(0, 60)
    elif kind == "noise":
        image = rng.integers(0, 256, (height, width, 3), dtype=np.uint8)
        image = cv2.GaussianBlur(image, (0, 0), float(rng.uniform(0.5, 4)))
    else:
        raise ValueError(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    turn = cv2.getRotationMatrix2D((width / 2, height / 2), float(rng.uniform(-20, 20)), 1.0)
    image = cv2.warpAffine(image, turn, (width, height), borderMode=cv2.BORDER_REFLECT)
    noise = rng.normal(0, rng.uniform(0, 6), image.shape)
    return np.clip(image + noise, 0, 255).astype(np.uint8)


def _colour(rng: np.random.Generator, low: int = 0, high: int = 256) -> tuple[int, int, int]:
    grey = int(rng.integers(low, high))
    return (grey, grey, grey)
