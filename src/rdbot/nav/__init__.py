"""Navigation on the floor plan: map.bin, the coarse grid, the A* planner and the path follower."""

from rdbot.nav.follower import FollowerConfig, PathFollower
from rdbot.nav.grid import MAX_GRID_CELLS, CoarseGrid
from rdbot.nav.mapbin import MapFormatError, read_map, write_map
from rdbot.nav.planner import NoPath, astar
from rdbot.nav.waypoints import MAX_PATH, PathTooLong, waypoints

__all__ = [
    "MAX_GRID_CELLS",
    "CoarseGrid",
    "MapFormatError",
    "read_map",
    "write_map",
    "MAX_PATH",
    "FollowerConfig",
    "PathFollower",
    "NoPath",
    "PathTooLong",
    "astar",
    "waypoints",
]
