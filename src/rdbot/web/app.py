"""The ASGI app: SPEC §5's API, the WebSocket /ws and the dashboard, over a RobotService.

    app = create_app(service, open_accounts(data_dir, service.site_map.room_names()))
    uvicorn.run(app, host="127.0.0.1", port=8080)

Every error is a JSON body {"ok": false, "msg": "..."} with a 4xx status; OpenAPI lives at /docs.
This module assembles the parts: `routes/` (the HTTP API and pages), `socket` (/ws), `auth`,
`limits`, `problems`, `hosts` and `headers`.
"""

import asyncio
import contextlib
import logging
import time
from collections.abc import AsyncIterator, Callable, Sequence

from fastapi import FastAPI
from fastapi_offline import FastAPIOffline
from starlette.middleware.body_limit import RequestBodyLimitMiddleware

from rdbot.vision import CameraModel
from rdbot.web.accounts import Accounts
from rdbot.web.auth import camera_or_staff
from rdbot.web.camera import camera_routes
from rdbot.web.context import WebContext
from rdbot.web.headers import SecurityHeaders
from rdbot.web.hosts import TrustedHosts
from rdbot.web.hosts import allowed_hosts as default_hosts
from rdbot.web.limits import JSON_BODY_LIMIT
from rdbot.web.problems import TooLargeAsProblem, add_error_handlers, document_errors_as_sent
from rdbot.web.routes.floorplan import add_floorplan_routes
from rdbot.web.routes.login import add_login_routes
from rdbot.web.routes.pages import add_page_routes
from rdbot.web.routes.robot import add_robot_routes
from rdbot.web.service import RobotService
from rdbot.web.sessions import LoginLimiter, Sessions
from rdbot.web.socket import add_socket_route, status_loop

log = logging.getLogger("rdbot.web")


def create_app(
    service: RobotService,
    accounts: Accounts,
    *,
    sessions: Sessions | None = None,
    limiter: LoginLimiter | None = None,
    clock: Callable[[], float] = time.monotonic,
    trusted_origins: Sequence[str] = (),
    allowed_hosts: Sequence[str] | None = None,
    status_period_s: float = 1.0,
    camera: CameraModel | None = None,
) -> FastAPI:
    """The web app serving `service` to staff and patients authenticated by `accounts`.

    `clock` (monotonic seconds) times sessions and the log-in limiter; `trusted_origins` lists
    extra origins (e.g. "https://robot.ward-3.example") allowed to send state-changing requests
    besides the page's own; `allowed_hosts` the Host names answered (default: `hosts.allowed_hosts`
    of 127.0.0.1: localhost, loopback, the machine's names; `serving.Exposure.hosts` gives the
    list for a served address; "*" answers any); `status_period_s` is how often each dashboard
    gets a `snapshot` (the whole /status body for its actor; also sent on connecting and on `hello`);
    `camera` is the phone's calibration for POST /camera/frame (None: the default 60° pinhole).
    """
    ctx = WebContext(
        service, accounts, sessions or Sessions(), limiter or LoginLimiter(), clock,
        frozenset(o.rstrip("/") for o in trusted_origins), status_period_s,
    )

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        ctx.hub.bind(asyncio.get_running_loop())
        unsubscribe = service.subscribe(ctx.hub.publish)
        defaults = accounts.defaults_in_force()
        if defaults:
            log.warning("demonstration defaults in force (%s): change them with `rdbot users`",
                        ", ".join(defaults))
        ticker = asyncio.create_task(status_loop(ctx))
        try:
            yield
        finally:
            ticker.cancel()
            unsubscribe()

    app = FastAPIOffline(
        title="R.D robot",
        version="1",
        description="Hospital delivery robot: status, orders, log-in, camera detections, floor plan. "
        "Authenticate with POST /auth, then the cookie or `Authorization: Bearer <token>`.",
        lifespan=lifespan,
        swagger_ui_parameters={"validatorUrl": None},  # the public validator is not reachable offline
    )
    add_error_handlers(app)
    document_errors_as_sent(app)
    add_login_routes(app, ctx)
    add_robot_routes(app, ctx)
    add_floorplan_routes(app, ctx)
    app.include_router(camera_routes(lambda req, token: camera_or_staff(ctx, req, token), service, camera))
    add_socket_route(app, ctx)
    add_page_routes(app)
    hosts = list(allowed_hosts) if allowed_hosts is not None else default_hosts("127.0.0.1")
    # every body at most 16 KB; a route taking more says so: @app.post(..., max_body_size=...)
    app.add_middleware(RequestBodyLimitMiddleware, max_body_size=JSON_BODY_LIMIT)
    app.add_middleware(TooLargeAsProblem)
    app.add_middleware(TrustedHosts, hosts=hosts)
    app.add_middleware(SecurityHeaders)
    return app
