"""Navigation on the floor plan: map.bin, the coarse grid, the A* planner and the path follower."""

from rdbot.nav.planner import NoPath, astar
from rdbot.nav.waypoints import MAX_PATH, PathTooLong, waypoints

__all__ = [
    "MAX_PATH",
    "NoPath",
    "PathTooLong",
    "astar",
    "waypoints",
]
