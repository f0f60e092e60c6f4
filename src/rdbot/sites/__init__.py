"""Sites: a deployment described in one TOML file (map, markers, rooms, kitchen), and the shipped floor-f.

    site = resolve_site("floor-f")          # or a path to a site file
    site.markers[29].pose                   # where the robot stands to read the kitchen marker
    site.grid().blocked                     # the inflated coarse grid the planner works on
"""

from rdbot.sites.fields import SiteError
from rdbot.sites.loader import MAX_MARKER_ID, default_pin, demo_site, load_site, resolve_site, shipped_sites
from rdbot.sites.model import KITCHEN, Marker, Room, Site, UnknownPlace, calibrated_pose

__all__ = [
    "KITCHEN",
    "MAX_MARKER_ID",
    "Marker",
    "Room",
    "Site",
    "SiteError",
    "UnknownPlace",
    "calibrated_pose",
    "default_pin",
    "demo_site",
    "load_site",
    "resolve_site",
    "shipped_sites",
]
