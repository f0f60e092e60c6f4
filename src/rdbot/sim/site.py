"""A simulated World built from a Site: its fine walls, markers, charger dock, and its [sim] settings table.

The charger's dock is home: where the robot stands to read the kitchen marker.

    world = world_from_site(demo_site(), seed=3, people=6)

The site's [sim] table may set (every key optional):
- `people`: how many pedestrians wander the floor (default 6);
- `seed`: the seed of every noise source (default 0);
- `start`: [x, y, angle_deg], the robot's starting pose (default: the kitchen marker's calibrated pose);
- `trolleys`: a list of [x, y, length, width, angle_deg] boxes that are not on the map;
- `battery_pct`: the battery's charge at the start (default: full).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

from rdbot.geometry import Pose
from rdbot.settings import from_settings
from rdbot.sim.floor import Floor
from rdbot.sim.scenery.obstacles import Box, Obstacle
from rdbot.sim.world import World, WorldParams
from rdbot.sites import Site


@dataclass(frozen=True, slots=True)
class SimSettings:
    """The [sim] table of a site file (see the module docstring)."""

    people: int = 6
    seed: int = 0
    start: tuple[float, ...] = ()
    trolleys: tuple[tuple[float, ...], ...] = ()
    battery_pct: float | None = None

    def __post_init__(self) -> None:
        if self.people < 0:
            raise ValueError(f"setting 'sim.people' must be 0 or more, got {self.people}")
        if self.seed < 0:
            raise ValueError(f"setting 'sim.seed' must be 0 or more, got {self.seed}")
        if self.start and len(self.start) != 3:
            raise ValueError(f"setting 'sim.start' must be [x, y, angle_deg], got {list(self.start)}")
        for i, trolley in enumerate(self.trolleys):
            if len(trolley) != 5:
                raise ValueError(
                    f"setting 'sim.trolleys[{i}]' must be [x, y, length, width, angle_deg], "
                    f"got {list(trolley)}"
                )
        if self.battery_pct is not None and not 0 <= self.battery_pct <= 100:
            raise ValueError(f"setting 'sim.battery_pct' must be in 0..100, got {self.battery_pct}")

    @classmethod
    def from_site(cls, site: Site) -> SimSettings:
        """The site's [sim] table over the defaults; a bad key or value raises ValueError naming it."""
        return from_settings(cls, site.sim_settings, "sim")


def start_pose(site: Site, settings: SimSettings) -> Pose:
    """Where the robot starts: [sim] start, else where it stands to read the kitchen marker."""
    if settings.start:
        x, y, angle = settings.start
        return Pose(x, y, math.radians(angle))
    return site.markers[site.kitchen_marker].pose


def world_from_site(
    site: Site,
    *,
    seed: int | None = None,
    people: int | None = None,
    start: Pose | None = None,
    obstacles: Iterable[Obstacle] = (),
    params: WorldParams | None = None,
) -> World:
    """A World on the site's floor; arguments given here override its [sim] table."""
    settings = SimSettings.from_site(site)
    trolleys = [Box(x, y, length, width, math.radians(deg)) for x, y, length, width, deg in settings.trolleys]
    floor = Floor(site.walls(), site.meters_per_pixel, [*trolleys, *obstacles])
    params = WorldParams() if params is None else params
    if settings.battery_pct is not None:
        params = replace(params, battery=replace(params.battery, start_pct=settings.battery_pct))
    return World(
        floor,
        start_pose(site, settings) if start is None else start,
        markers=site.markers.values(),
        params=params,
        seed=settings.seed if seed is None else seed,
        people=settings.people if people is None else people,
        dock=site.markers[site.kitchen_marker].pose,
    )
