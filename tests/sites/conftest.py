"""A small site on disk to break in every way: a 10 m x 6 m plan with one inner wall, three markers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rdbot.nav import write_map

MPP = 0.02

SMALL_SITE = """\
name = "small"
map = "map.bin"
meters_per_pixel = 0.02
kitchen_marker = 1

[[marker]]
id = 1
x = 0.2
y = 1.5
facing = "east"
label = "Kitchen"

[[marker]]
id = 2
x = 5.0
y = 3.0
facing = "north"

[[marker]]
id = 3
x = 5.0
y = 3.1
facing = "south"

[[room]]
name = "R-101"
marker = 2

[[room]]
name = "R-102"
marker = 3
"""


def small_walls() -> np.ndarray:
    """10 m x 6 m: 0.2 m outer walls, and a wall at y 3.0-3.1 m from the west side to x = 7 m."""
    walls = np.zeros((round(6 / MPP), round(10 / MPP)), dtype=bool)
    edge = round(0.2 / MPP)
    walls[:edge, :] = walls[-edge:, :] = walls[:, :edge] = walls[:, -edge:] = True
    walls[round(3.0 / MPP) : round(3.1 / MPP), : round(7 / MPP)] = True
    return walls


class SiteFolder:
    """Writes site files (and the small map.bin) into a temporary folder."""

    base = SMALL_SITE

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        write_map(folder / "map.bin", small_walls())

    def write(self, text: str, name: str = "small.toml") -> Path:
        path = self.folder / name
        path.write_text(text)
        return path


@pytest.fixture
def site_folder(tmp_path: Path) -> SiteFolder:
    return SiteFolder(tmp_path)
