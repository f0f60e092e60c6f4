"""`rdbot sim`: the simulated hospital, robot and dashboard, served in real time (rdbot.run.simserve)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rdbot.cli.camera import add_camera_file_option, load_camera_file
from rdbot.cli.certs import add_tls_option, check_tls
from rdbot.cli.errors import CliError
from rdbot.cli.options import (
    add_camera_mode,
    add_exposure_args,
    add_site,
    check_accounts,
    check_bindable,
    check_counts,
    check_speed,
    data_folder,
    exposure_from_args,
    rooms,
    say,
    site_arg,
)
from rdbot.cli.recording import add_options as record_options
from rdbot.cli.recording import check as check_record
from rdbot.cli.recording import start as start_recording
from rdbot.web.accounts import default_data_dir


def register(subparsers: Any) -> None:
    """Add `rdbot sim`."""
    sim = subparsers.add_parser(
        "sim",
        help="the simulated hospital, robot and dashboard: open the printed URL and order a delivery",
        description="Start the simulated hospital floor, the robot (brain and base over the real wire) "
        "and the dashboard; print its URL and the demonstration credentials.",
    )
    add_site(sim)
    sim.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1)")
    sim.add_argument("--port", type=int, default=8080, help="port to serve on (default 8080; 0 = any free)")
    add_exposure_args(sim)
    sim.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    sim.add_argument("--data", type=Path, default=None, metavar="DIR",
                     help=f"accounts and store folder (default {default_data_dir()}, the same as"
                     " `rdbot users` and `rdbot brain`; the simulation's store is sim.sqlite there)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the simulated world (default %(default)s)")
    sim.add_argument("--people", type=int, default=4,
                     help="pedestrians in the corridors (default %(default)s, whatever the site)")
    sim.add_argument("--demo", metavar="ROOMS", default=None,
                     help="let a scripted nurse and patients deliver to these rooms, e.g. F-032,F-024")
    record_options(sim)
    add_tls_option(sim)
    add_camera_file_option(sim)
    add_camera_mode(sim)
    sim.set_defaults(run=_sim)


def _sim(args: argparse.Namespace) -> int:
    from rdbot.web.ready import collector_paused

    with collector_paused() as served:  # start-up builds what lives for good (site, app): frozen once served
        return _serve(args, served)


def _serve(args: argparse.Namespace, served: Callable[[], None]) -> int:
    import asyncio

    from rdbot.run.simserve import serve_sim

    check_speed(args.speed)
    check_counts(args, "people", "seed")
    exposure = exposure_from_args(args)
    site = site_arg(args.site)
    demo = rooms(site, args.demo, "--demo") if args.demo else ()
    data = data_folder(args.data)
    check_bindable(args.host, args.port, any_port=True)
    check_accounts(data, site.rooms)
    check_record(args)
    tls, camera = check_tls(args.tls), load_camera_file(args.camera_file)
    recorders: list[Any] = []
    recording = args.record is not None or args.foxglove is not None

    def record(sim: Any) -> None:
        from rdbot.record.recorder import Recorder

        recorders.append(start_recording(Recorder.for_simulation(sim), args, say))

    def ready(text: str) -> None:
        say(text)
        served()

    try:
        asyncio.run(serve_sim(site, data, host=args.host, port=args.port, speed=args.speed, seed=args.seed,
                              people=args.people, demo_orders=demo, exposure=exposure, on_ready=ready,
                              started=record if recording else None, tls=tls, camera=camera,
                              camera_frames=args.camera == "frames"))
    except OSError as exc:
        raise CliError(f"cannot serve on {args.host}:{args.port}: {exc.strerror or exc}") from None
    finally:
        for recorder in recorders:
            recorder.close()
    return 0
