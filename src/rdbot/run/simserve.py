"""`rdbot sim`: the simulated hospital, robot and dashboard in one process, paced to the wall clock."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from pathlib import Path

from rdbot.run.actors import Delays
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.sites import Site

_MAX_BLOCK_S = 0.02  # the longest the simulation may hold the event loop in one go (wall seconds)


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

    With `demo_orders`, a scripted nurse and patients play the ward (a newcomer just watches);
    otherwise people order, load and type codes from the dashboard, and only the trays are
    handled by the simulation's hands.
    """
    import uvicorn

    from rdbot.web.accounts import open_accounts
    from rdbot.web.app import create_app

    data_dir.mkdir(parents=True, exist_ok=True)
    options = SimOptions(seed=seed, people=people, orders=demo_orders, scripted=bool(demo_orders),
                         delays=Delays())
    sim = Simulation(site, data_dir / "rdbot.sqlite", options)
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
        on_ready(_banner(host, bound, accounts.defaults_in_force(), speed))
    try:
        await serving
    finally:
        stepping.cancel()
        sim.close()


def _banner(host: str, port: int, defaults: list[str], speed: float) -> str:
    lines = [f"R.D simulation running at {speed:g}x real time", f"  dashboard: http://{host}:{port}/"]
    if defaults:
        lines += [
            "  staff:     admin / robot2024   or   infirmier / soins123",
            "  patient:   room F-024 with PIN 0024 (the last 4 digits of the room)",
            f"  warning: demonstration credentials in force ({', '.join(defaults)}):"
            " change them with `rdbot users` before real use",
        ]
    lines.append("  stop with Ctrl+C")
    return "\n".join(lines)
