"""`rdbot sim`: the simulated hospital, robot and dashboard in one process, paced to the wall clock."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from pathlib import Path

from rdbot.run.actors import Delays
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.run.simworld import SIM_WORLD
from rdbot.sites import Site
from rdbot.vision.camera import CameraModel
from rdbot.web.accounts import DEMO_STAFF, Accounts, default_pin, open_accounts
from rdbot.web.certs import tls_config
from rdbot.web.ready import until_serving
from rdbot.web.serving import LOCAL, Exposure, server_config

SIM_STORE = "sim.sqlite"
"""The simulation's store file in the data folder, apart from the robot's `rdbot.sqlite`."""

_MAX_BLOCK_S = 0.02  # the longest the simulation may hold the event loop in one go (wall seconds)
_ANY_ADDRESS = ("", "0.0.0.0", "::")


async def pace(sim: Simulation, speed: float, *, frame_s: float = 0.01) -> None:
    """Step `sim` so that simulated time runs `speed` times faster than the wall clock, forever.

    If the machine cannot keep up, simulated time falls behind rather than starving the web app.
    """
    loop = asyncio.get_running_loop()
    wall0, sim0 = loop.time(), sim.now
    while True:
        target = sim0 + (loop.time() - wall0) * speed
        deadline = loop.time() + _MAX_BLOCK_S
        while sim.now < target and loop.time() < deadline:
            sim.step()
        if sim.now < target - 1.0:  # fell behind by more than a simulated second: stop trying to catch up
            wall0, sim0 = loop.time(), sim.now
        await asyncio.sleep(frame_s)


async def serve_sim(
    site: Site,
    data_dir: Path,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    speed: float = 1.0,
    seed: int = 0,
    people: int = 4,
    demo_orders: tuple[str, ...] = (),
    exposure: Exposure = LOCAL,
    on_ready: Callable[[str], None] = print,
    started: Callable[[Simulation], None] | None = None,
    tls: tuple[Path, Path] | None = None,
    camera: CameraModel | None = None,
    camera_frames: bool = False,
) -> None:
    """Serve the dashboard of a simulated robot until cancelled.

    `data_dir` holds the accounts (the same `accounts.json` as `rdbot users` and `rdbot brain`),
    the simulation's store, `SIM_STORE`, and its world, `SIM_WORLD`: a restarted `rdbot sim`
    comes back where it stopped (`Simulation`'s `world_path`). With `demo_orders`, a scripted
    nurse and patients play the ward (a newcomer just watches); otherwise people order, load and
    type codes from the dashboard, and only the trays are handled by the simulation's hands.
    `exposure` says which Host names the dashboard answers besides the served address and which
    proxy it believes. `tls` (certificate, key) serves HTTPS; `camera` is the phone camera's
    calibration (None: the default pinhole); `camera_frames` has the simulated camera render frames
    read by the real detector.
    """
    import uvicorn

    from rdbot.web.app import create_app

    data_dir.mkdir(parents=True, exist_ok=True)
    options = SimOptions(seed=seed, people=people, orders=demo_orders, scripted=bool(demo_orders),
                         delays=Delays(), camera_frames=camera_frames)
    sim = Simulation(site, data_dir / SIM_STORE, options, world_path=data_dir / SIM_WORLD, build_world=False)
    accounts = open_accounts(data_dir, site.rooms)
    exposure = exposure.with_certificate(tls)
    app = create_app(sim.service, accounts, allowed_hosts=exposure.hosts(host), camera=camera)
    server = uvicorn.Server(server_config(app, host, port, exposure, **tls_config(tls)))
    serving = asyncio.create_task(server.serve())
    stepping: asyncio.Task[None] | None = None
    try:
        bound = await until_serving(server, [serving], https=tls is not None)
        if bound is not None:
            on_ready(banner(site.name, host, bound, accounts, speed, demo_orders, https=tls is not None))
            stepping = asyncio.create_task(_run_world(sim, speed, started, on_ready))
        await serving
    finally:
        if stepping is not None:
            stepping.cancel()
        sim.close()


async def _run_world(sim: Simulation, speed: float, started: Callable[[Simulation], None] | None,
                     say: Callable[[str], None]) -> None:
    """Build the world (first compiling the simulator, on a first start) off the loop, then pace it."""
    from rdbot.run.warmup import SIM_KERNELS, compiled, first_start_line, run_warm_up

    if not await asyncio.to_thread(compiled, SIM_KERNELS):
        say(first_start_line("the simulator"))
        await run_warm_up()
    await asyncio.to_thread(sim.build_world)
    if started is not None:
        started(sim)
    await pace(sim, speed)


def banner(
    site_name: str, host: str, port: int, accounts: Accounts, speed: float, demo_orders: tuple[str, ...] = (),
    https: bool = False,
) -> str:
    """What `rdbot sim` prints once serving: the URL to open, how to log in, where the accounts are."""
    shown = "127.0.0.1" if host in _ANY_ADDRESS else f"[{host}]" if ":" in host else host
    url = f"http{'s' if https else ''}://{shown}:{port}/"
    lines = [f"R.D simulation of {site_name} running at {speed:g}x real time",
             f"  dashboard: {url}   (API: {url}docs)",
             f"  camera:    {url}camera   (a phone on the network needs --tls: see docs/web.md)"]
    if host in _ANY_ADDRESS:
        lines.append(f"             also on this machine's network addresses, port {port}")
    staff = [f"{name} / {DEMO_STAFF[name]}" for name in accounts.default_staff() if name in DEMO_STAFF]
    if staff:
        lines.append("  staff:     " + "   or   ".join(staff))
    rooms = accounts.default_pin_rooms()
    if rooms:
        room = min(rooms)
        lines.append(f"  patient:   room {room} with PIN {default_pin(room)} (the last 4 digits of the room)")
    if demo_orders:
        lines.append(f"  demo:      a scripted nurse sends the robot to {', '.join(demo_orders)}:"
                     " log in as staff and watch")
    defaults = accounts.defaults_in_force()
    note = "demonstration defaults: change them with `rdbot users`" if defaults else "set with `rdbot users`"
    lines += [f"  accounts:  {accounts.path} ({note})", "  stop with Ctrl+C"]
    return "\n".join(lines)
