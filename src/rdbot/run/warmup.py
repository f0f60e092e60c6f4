"""The first start's compiling, done once into numba's cache folder, in a process of its own.

numba compiles a kernel the first time it is called and, with `cache=True` (every kernel here),
keeps the machine code in its cache folder (NUMBA_CACHE_DIR, else `__pycache__` beside the
source) for every later process. A cold cache costs tens of seconds of compiling; a warm one a
fraction of a second of loading. `compiled(kernels)` tells the two apart without compiling
anything; `warm_up()` fills the cache by running a short lock-step delivery (simulator, people,
planner, localiser: the kernels a served robot calls), and `python -m rdbot.run.warmup` does that
at a low priority, so `rdbot sim` and `rdbot brain` serve their dashboards while it runs:

    if not compiled(SIM_KERNELS):
        print(first_start_line("the simulator"))
        await run_warm_up()
"""

from __future__ import annotations

import asyncio
import importlib
import os
import sys
import tempfile
from pathlib import Path

BRAIN_KERNELS = ("rdbot.nav.jps:search", "rdbot.nav.alt:_dijkstra_kernel", "rdbot.nav.waypoints:_shortcuts",
                 "rdbot.locate.wallrays:march", "rdbot.locate.wallrays:match")
"""The brain's compiled entry points (planner and localiser): all cached means a warm start."""

SIM_KERNELS = BRAIN_KERNELS + ("rdbot.sim.kernels.glide:glide", "rdbot.sim.kernels.edt:_squared_edt",
                               "rdbot.sim.kernels.walkers:walk", "rdbot.sim.kernels.rangers:read",
                               "rdbot.sim.kernels.geometry:trace", "rdbot.sim.kernels.routes:route",
                               "rdbot.sim.sensors:_in_view")
"""`rdbot sim`'s: the brain's and the simulator's."""

COLD_START_S = 20
"""About how long the warm-up takes on an idle core of the development machine (docs/running.md: a Pi 4's)."""

_NICE = 10  # the warm-up yields the CPU to the process serving the dashboard


def compiled(kernels: tuple[str, ...]) -> bool:
    """Whether numba's cache holds code for each of `kernels` ("module:function") for today's sources."""
    for name in kernels:
        module, function = name.split(":")
        dispatcher = getattr(importlib.import_module(module), function)
        try:  # numba's own index of the cached overloads: empty when missing or stale
            if not dispatcher._cache._cache_file._load_index():
                return False
        except AttributeError:  # a numba whose cache layout differs: do not hold anything up
            return True
    return True


def first_start_line(what: str) -> str:
    """The one line a first start prints while it compiles."""
    return (f"first start: compiling {what} into numba's cache (once, about {COLD_START_S} s;"
            " the dashboard serves meanwhile)…")


def warm_up() -> None:
    """Compile (or load) every kernel a served robot calls, by running a short seeded delivery."""
    from rdbot.run.lockstep import SimOptions, Simulation
    from rdbot.sites import demo_site

    site = demo_site()
    room = sorted(site.rooms)[0]
    with tempfile.TemporaryDirectory(prefix="rdbot-warmup-") as folder:
        sim = Simulation(site, Path(folder) / "warmup.sqlite", SimOptions(seed=0, people=2, orders=(room,)))
        try:
            sim.run_for(60.0)
        finally:
            sim.close()


async def run_warm_up() -> int:
    """Run `python -m rdbot.run.warmup` (same interpreter, same environment) to its end; its exit status."""
    process = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "rdbot.run.warmup",
        stdout=asyncio.subprocess.DEVNULL, stderr=asyncio.subprocess.PIPE,
    )
    try:
        _out, err = await process.communicate()
    except asyncio.CancelledError:
        process.kill()
        await process.wait()
        raise
    if process.returncode:
        print(f"rdbot: the warm-up failed ({err.decode(errors='replace').strip()[-300:]}); "
              "kernels compile as they are first used", file=sys.stderr, flush=True)
    return process.returncode or 0


def main() -> None:
    """`python -m rdbot.run.warmup`: fill numba's cache, at a low priority."""
    os.nice(_NICE)
    warm_up()


if __name__ == "__main__":
    main()
