"""`rdbot` starts fast: building the parser imports none of the heavy libraries the commands use."""

import json
import subprocess
import sys

from rdbot.cli import build_parser
from rdbot.sites.render import PIXELS_PER_METER
from rdbot.sites.scan import THRESHOLD

HEAVY = ("fastapi", "uvicorn", "numba", "numpy", "cv2", "cryptography")

_PROBE = """
import json, sys
import rdbot.cli
rdbot.cli.build_parser()
print(json.dumps({
    "heavy": sorted({m.split(".")[0] for m in sys.modules} & set(sys.argv[1:])),
    "rdbot": sorted(m for m in sys.modules if m.startswith("rdbot")),
}))
"""


def test_building_the_parser_imports_no_heavy_library():
    out = subprocess.run([sys.executable, "-c", _PROBE, *HEAVY], capture_output=True, text=True, check=True)
    loaded = json.loads(out.stdout)
    assert loaded["heavy"] == [], (
        f"`rdbot --help` imports {loaded['heavy']}: move that import into the command's run function "
        f"(modules loaded: {loaded['rdbot']})"
    )


def test_help_shows_the_real_defaults_of_map_import_and_render():
    parser = build_parser()
    imported = parser.parse_args(["map", "import", "plan.png", "--meters-per-pixel", "0.01", "-o", "m.bin"])
    rendered = parser.parse_args(["map", "render", "floor-f", "-o", "f.png"])
    assert imported.threshold == THRESHOLD and rendered.scale == PIXELS_PER_METER


def test_package_names_load_on_first_use_and_keep_their_meaning():
    probe = """
import sys
import rdbot.nav, rdbot.protocol, rdbot.sim
before = "numba" in sys.modules
import rdbot.nav.waypoints            # the submodule first, then the package's function of that name
from rdbot.nav import astar, waypoints
from rdbot.protocol import memory_pair
from rdbot.sim import World, kernels
assert callable(waypoints) and waypoints is rdbot.nav.waypoints, waypoints
assert "waypoints" in dir(rdbot.nav) and kernels.__name__ == "rdbot.sim.kernels"
try:
    rdbot.nav.no_such_name
except AttributeError as exc:
    assert "no_such_name" in str(exc)
print(before)
"""
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
