"""The simulated hospital: floor, robot body, sensors, people, the World, and driving the base in it."""

from rdbot._lazy import lazy_exports

__all__ = [
    "Activity",
    "BaseRun",
    "BatteryParams",
    "BodyParams",
    "Box",
    "CameraParams",
    "Collision",
    "Contact",
    "CrowdParams",
    "Disc",
    "Floor",
    "GyroParams",
    "Pedestrian",
    "PersonView",
    "Sample",
    "SimHardware",
    "SimSettings",
    "SonarParams",
    "World",
    "WorldParams",
    "drive_base",
    "parse_script",
    "sim_hardware",
    "world_from_site",
]

# Loaded on first use: the world's ray casts compile with numba, which `rdbot --help` should not wait for.
lazy_exports(__name__, {
    "drive": ("BaseRun", "Sample", "drive_base", "parse_script"),
    "floor": ("Floor",),
    "hardware": ("SimHardware", "sim_hardware"),
    "scenery.obstacles": ("Box", "Disc"),
    "scenery.people": ("Activity", "CrowdParams", "Pedestrian", "PersonView"),
    "robot": ("BatteryParams", "BodyParams"),
    "sensors": ("CameraParams", "GyroParams", "SonarParams"),
    "site": ("SimSettings", "world_from_site"),
    "world": ("Collision", "Contact", "World", "WorldParams"),
})
