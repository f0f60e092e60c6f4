"""What `rdbot sim` keeps of its simulated world, so a restarted demonstration comes back where it was.

The robot's true pose, whether a tray is on the payload button, the battery's charge and the
seed of the people are written beside the simulation's store (`SIM_WORLD`, JSON, replaced
atomically) once a simulated second; a restarted `rdbot sim` puts the world back as it was and
the brain, resumed from the store, checks it against what the base reports.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

SIM_WORLD = "sim-world.json"
"""The saved world's file in the data folder, beside the simulation's store."""


@dataclass(frozen=True, slots=True)
class SavedWorld:
    """The parts of a simulated world a restart restores."""

    x: float
    y: float
    theta: float
    tray: bool
    battery_pct: float
    seed: int

    def save(self, path: Path) -> None:
        """Write this to `path` atomically (a kill at any moment leaves the old or the new file)."""
        temporary = path.with_name(path.name + ".tmp")
        temporary.write_text(json.dumps(asdict(self)), encoding="utf-8")
        os.replace(temporary, path)

    @classmethod
    def load(cls, path: Path) -> SavedWorld | None:
        """The world saved at `path`, or None when there is none; ValueError naming the file if it is bad."""
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: not a saved world ({exc}); delete it to start afresh") from None
        try:
            return cls(
                x=float(data["x"]), y=float(data["y"]), theta=float(data["theta"]), tray=bool(data["tray"]),
                battery_pct=float(data["battery_pct"]), seed=int(data["seed"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: a saved simulated world needs x, y, theta, tray, battery_pct and"
                             f" seed ({exc!r}); delete it to start afresh") from None
