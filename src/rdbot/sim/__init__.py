"""The simulated hospital: floor, robot body, sensors, people, the World, and driving the base in it."""

from rdbot.sim.drive import BaseRun, Sample, drive_base, parse_script
from rdbot.sim.floor import Box, Disc, Floor
from rdbot.sim.hardware import SimHardware, sim_hardware
from rdbot.sim.people import Activity, CrowdParams, Pedestrian, PersonView
from rdbot.sim.robot import BatteryParams, BodyParams
from rdbot.sim.sensors import CameraParams, GyroParams, SonarParams
from rdbot.sim.site import SimSettings, world_from_site
from rdbot.sim.world import Collision, Contact, World, WorldParams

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
