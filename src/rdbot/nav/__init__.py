"""Navigation on the floor plan: map.bin, the coarse grid, the JPS + ALT planner and the path follower."""

from rdbot._lazy import lazy_exports

__all__ = [
    "MAX_GRID_CELLS",
    "CoarseGrid",
    "MapFormatError",
    "read_map",
    "write_map",
    "MAX_PATH",
    "FollowerConfig",
    "PathFollower",
    "GridCache",
    "NoPath",
    "PathTooLong",
    "astar",
    "waypoints",
]

# Loaded on first use: the planner compiles with numba, which `rdbot --help` should not wait for.
lazy_exports(__name__, {
    "follower": ("FollowerConfig", "PathFollower"),
    "grid": ("MAX_GRID_CELLS", "CoarseGrid"),
    "alt": ("GridCache",),
    "mapbin": ("MapFormatError", "read_map", "write_map"),
    "planner": ("NoPath", "astar"),
    "waypoints": ("MAX_PATH", "PathTooLong", "waypoints"),
})
