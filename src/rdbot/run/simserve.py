"""`rdbot sim`: the simulated hospital, robot and dashboard in one process, paced to the wall clock."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from pathlib import Path

from rdbot.run.actors import Delays
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.run.simworld import SIM_WORLD
from rdbot.sites import Site
from rdbot.web.accounts import DEMO_STAFF, Accounts, default_pin, open_accounts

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
    on_ready: Callable[[str], None] = print,
    started: Callable[[Simulation], None] | None = None,
) -> None:
    """Serve the dashboard of a simulated robot until cancelled.

    `data_dir` holds the accounts (the same `accounts.json` as `rdbot users` and `rdbot brain`),
    the simulation's store, `SIM_STORE`, and its world, `SIM_WORLD`: a restarted `rdbot sim`
    comes back where it stopped (`Simulation`'s `world_path`). With `demo_orders`, a scripted
    nurse and patients play the ward (a newcomer just watches); otherwise people order, load and
    type codes from the dashboard, and only the trays are handled by the simulation's hands.
    """
    import uvicorn

    from rdbot.web.app import create_app

    data_dir.mkdir(parents=True, exist_ok=True)
    options = SimOptions(seed=seed, people=people, orders=demo_orders, scripted=bool(demo_orders),
                         delays=Delays())
    sim = Simulation(site, data_dir / SIM_STORE, options, world_path=data_dir / SIM_WORLD)
    accounts = open_accounts(data_dir, site.rooms)
    app = create_app(sim.service, accounts)
    server = uvicorn.Server(uvicorn.Config(app, host=host, port=port, log_level="warning"))
    if started is not None:
        started(sim)
    serving = asyncio.create_task(server.serve())
    while not server.started and not serving.done():
        await asyncio.sleep(0.05)
    stepping = asyncio.create_task(pace(sim, speed))
    if server.started:
        bound = server.servers[0].sockets[0].getsockname()[1] if server.servers else port
        on_ready(banner(site.name, host, bound, accounts, speed, demo_orders))
    try:
        await serving
    finally:
        stepping.cancel()
        sim.close()


def banner(
    site_name: str, host: str, port: int, accounts: Accounts, speed: float, demo_orders: tuple[str, ...] = ()
) -> str:
    """What `rdbot sim` prints once serving: the URL to open, how to log in, where the accounts are."""
    shown = "127.0.0.1" if host in _ANY_ADDRESS else f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{port}/"
    lines = [f"R.D simulation of {site_name} running at {speed:g}x real time",
             f"  dashboard: {url}   (API: {url}docs)"]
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
