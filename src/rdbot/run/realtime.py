"""The brain's real-time shell: the brain on a serial port, with its web app, in one asyncio loop.

`serve_brain` runs the BrainCore in an asyncio loop: telemetry is handled the moment its bytes are
readable (no polling latency), a timer ticks the core between packets so commands keep flowing,
and the dashboard's web app is served from the same loop. Each tick beats the supervisor's
heartbeat: a loop that hangs is a panic reset (rdbot.run.supervisor). `run_brain_worker` is that
supervised process: `serve_brain` with the heartbeat, the ready signal and the GPIO keypad.

(`rdbot.run.virtual_base` is the other end of the line: the simulated robot, for `rdbot base`.)
"""

from __future__ import annotations

import asyncio
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rdbot.brain.core import BrainCore
from rdbot.brain.pins import BrainPins
from rdbot.protocol import LinkError, SerialLink
from rdbot.run.gpio_keypad import GpioKeypad, key_request
from rdbot.run.service import BrainService
from rdbot.run.supervisor import Heartbeat
from rdbot.sites import Site
from rdbot.store import Store
from rdbot.vision.camera import CameraModel
from rdbot.web.certs import tls_config
from rdbot.web.ready import collector_paused, until_serving
from rdbot.web.serving import LOCAL, Exposure, server_config


class _Line:
    """The brain's serial line: telemetry handed to `on_bytes` as it arrives, commands written out.

    A port that fails (unplugged, the other end gone) is closed and reopened every `retry_s`
    until it comes back; meanwhile commands are dropped and counted (the base stops on its own
    3 s watchdog, the brain alerts when telemetry stops) and nothing else stops.
    """

    def __init__(
        self,
        link: SerialLink,
        loop: asyncio.AbstractEventLoop,
        on_bytes: Callable[[bytes], None],
        log: Callable[[str], None],
        retry_s: float = 1.0,
    ) -> None:
        self._link: SerialLink | None = link
        self._path = link.name
        self._loop = loop
        self._on_bytes = on_bytes
        self._log = log
        self._retry_s = retry_s
        self._reopening: asyncio.Task[None] | None = None
        self.dropped_bytes = 0
        loop.add_reader(link.fileno(), self._readable)

    @property
    def name(self) -> str:
        """The port's device path."""
        return self._path

    def write(self, data: bytes) -> None:
        """Send `data`, or count it as dropped while the port is down."""
        if self._link is None:
            self.dropped_bytes += len(data)
            return
        try:
            self._link.write(data)
        except LinkError as exc:
            self.dropped_bytes += len(data)
            self._down(exc)

    def read(self) -> bytes:
        """Nothing: telemetry is pushed to `on_bytes` the moment it is readable."""
        return b""

    def _readable(self) -> None:
        assert self._link is not None
        try:
            data = self._link.read()
        except LinkError as exc:
            self._down(exc)
            return
        if data:
            self._on_bytes(data)

    def _down(self, exc: LinkError) -> None:
        if self._link is None:
            return
        self._loop.remove_reader(self._link.fileno())
        self._link.close()
        self._link = None
        self._log(f"{exc}; reopening {self._path} every {self._retry_s:g} s")
        self._reopening = self._loop.create_task(self._reopen())

    async def _reopen(self) -> None:
        while True:
            await asyncio.sleep(self._retry_s)
            try:
                link = SerialLink.open(self._path)
            except LinkError:
                continue
            self._link = link
            self._loop.add_reader(link.fileno(), self._readable)
            self._log(f"serial port {self._path} is back")
            return

    def close(self) -> None:
        """Stop reading and release the port."""
        if self._reopening is not None:
            self._reopening.cancel()
        if self._link is not None:
            self._loop.remove_reader(self._link.fileno())
            self._link.close()
            self._link = None


async def serve_brain(
    site: Site,
    link: SerialLink,
    data_dir: Path,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    tick_s: float = 0.02,
    heartbeat: Heartbeat | None = None,
    simulation: bool = False,
    exposure: Exposure = LOCAL,
    keypad: Callable[[Callable[[str], None]], Any] | None = None,
    on_ready: Callable[[str], None] = print,
    tls: tuple[Path, Path] | None = None,
    camera: CameraModel | None = None,
    log: Callable[[str], None] = lambda text: print(f"rdbot brain: {text}", file=sys.stderr, flush=True),
    started: Callable[[BrainService], None] | None = None,
) -> None:
    """Run the brain on `link` with its store in `data_dir` and its dashboard on host:port.

    Returns when the web server is stopped (SIGINT/SIGTERM); raises `OSError` if it cannot
    serve on host:port, and whatever breaks a tick (the supervisor then restarts the process).
    `simulation` says the base on the line is a simulated one (`rdbot base`): the dashboard
    shows it and offers its virtual keypad. `exposure`: the Host names and the proxy, as `rdbot sim`'s.
    `keypad` builds the robot's own keypad (a `rdbot.run.gpio_keypad.GpioKeypad`) from the callback
    its keys go to, from its own thread: each becomes the brain request the virtual keypad sends.
    `tls` (certificate, key) serves HTTPS; `camera` is the phone camera's calibration for
    POST /camera/frame (None: the default pinhole). `started` is called with the brain's service
    before its first tick (a recorder taps it there).
    """
    import uvicorn

    from rdbot.web.accounts import open_accounts
    from rdbot.web.app import create_app

    beat = heartbeat or Heartbeat(None)
    data_dir.mkdir(parents=True, exist_ok=True)
    store = Store(data_dir / "rdbot.sqlite")
    loop = asyncio.get_running_loop()
    failed: asyncio.Future[None] = loop.create_future()

    def on_bytes(data: bytes) -> None:
        try:
            service.tick(data)
        except Exception as exc:  # a tick that breaks is a panic reset: leave, the supervisor restarts us
            if not failed.done():
                failed.set_exception(exc)

    def submit_key(key: str) -> None:
        try:
            out = service.tick(requests=(key_request(key),))
        except Exception as exc:  # as a broken tick on bytes: a panic reset
            if not failed.done():
                failed.set_exception(exc)
            return
        for error in out.errors:  # nobody's dashboard sent it: the robot's log says why it did nothing
            log(f"keypad: key {key} refused: {error}")

    line = _Line(link, loop, on_bytes, log)
    core = BrainCore(site, restored=store.restore(), last_pose=store.restore_pose())
    service = BrainService(site, core, store, line, time.monotonic, simulation=simulation)
    accounts = open_accounts(data_dir, site.rooms)
    if started is not None:
        started(service)

    async def ticker() -> None:
        while True:
            service.tick()
            beat.beat()
            await asyncio.sleep(tick_s)

    exposure = exposure.with_certificate(tls)
    app = create_app(service, accounts, allowed_hosts=exposure.hosts(host), camera=camera)
    server = uvicorn.Server(server_config(app, host, port, exposure, lifespan="on", **tls_config(tls)))
    tasks = {asyncio.create_task(ticker()), asyncio.create_task(server.serve()), failed}
    pad = keypad(lambda key: loop.call_soon_threadsafe(submit_key, key)) if keypad is not None else None
    if pad is not None:
        pad.start()
    warming: asyncio.Task[None] | None = None
    try:
        bound = await until_serving(server, tasks, https=tls is not None)
        if bound is not None:
            scheme = "https" if tls else "http"
            on_ready(f"brain ready (pid {os.getpid()}): dashboard on {scheme}://{host}:{bound}/, "
                     f"base on {line.name}")
            warming = asyncio.create_task(_warm_up(log))
        done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        for task in done:
            task.result()  # a broken tick or server raises here
        if not server.started:
            raise OSError(f"cannot serve the dashboard on {host}:{port} (in use, or not an address here)")
    finally:
        if pad is not None:
            pad.close()
        for task in (*tasks, warming) if warming is not None else tasks:
            task.cancel()
        line.close()
        store.close()


def run_brain_worker(
    site: Site,
    link: SerialLink,
    data_dir: Path,
    *,
    host: str,
    port: int,
    simulation: bool,
    exposure: Exposure,
    keypad_pins: BrainPins | None,
    tls: tuple[Path, Path] | None,
    camera: CameraModel | None,
    started: Callable[[BrainService], None] | None = None,
) -> None:
    """The supervised brain process (`rdbot brain`'s worker): `serve_brain` until it is stopped,
    beating the supervisor's heartbeat and saying ready (to it and on stdout) once it serves; with
    `keypad_pins`, the robot's keypad is read on GPIO. Raises OSError as `serve_brain` does."""
    beat = Heartbeat.from_env()
    keypad = None
    if keypad_pins is not None:
        pins = keypad_pins
        keypad = lambda on_key: GpioKeypad(pins, on_key)  # noqa: E731 (built inside the brain's loop)

    with collector_paused() as served:  # start-up builds what lives for good (site, grid, app): frozen

        def ready(text: str) -> None:
            beat.ready()
            print(text, flush=True)
            served()

        asyncio.run(serve_brain(site, link, data_dir, host=host, port=port, heartbeat=beat,
                                simulation=simulation, exposure=exposure, keypad=keypad, on_ready=ready,
                                started=started, tls=tls, camera=camera))


async def _warm_up(log: Callable[[str], None]) -> None:
    """On a first start (numba's cache cold), compile the planner and the localiser in the background."""
    from rdbot.run.warmup import BRAIN_KERNELS, compiled, first_start_line, run_warm_up

    if not await asyncio.to_thread(compiled, BRAIN_KERNELS):
        log(first_start_line("the planner and the localiser"))
        await run_warm_up()
