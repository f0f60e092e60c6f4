"""Who is asking: the session token (cookie or Bearer), the same-origin rule, the route dependencies."""

from collections.abc import Callable
from typing import Annotated, Any
from urllib.parse import urlsplit

from fastapi import Depends, WebSocket
from fastapi import Request as HttpRequest
from fastapi.security import APIKeyCookie, HTTPAuthorizationCredentials, HTTPBearer

from rdbot.vocab import Actor, Role
from rdbot.web.context import WebContext
from rdbot.web.limits import camera_key, rate_check
from rdbot.web.problems import ApiError
from rdbot.web.views import is_staff

COOKIE = "rd_session"
_SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})

bearer_scheme = HTTPBearer(auto_error=False, description="the token returned by POST /auth")
cookie_scheme = APIKeyCookie(name=COOKIE, auto_error=False, description="set by POST /auth")


def token_of(request: HttpRequest | WebSocket, bearer: HTTPAuthorizationCredentials | None) -> str | None:
    """The session token a request carries: its Bearer credentials, else the cookie."""
    if bearer is not None and bearer.credentials:
        return bearer.credentials
    return request.cookies.get(COOKIE) or None


def same_origin(headers: Any, trusted: frozenset[str]) -> bool:
    """Whether the request's Origin (if any) is the page's own host or a trusted origin."""
    origin = headers.get("origin")
    if origin is None:
        return True
    if origin.rstrip("/") in trusted:
        return True
    parts = urlsplit(origin)
    return bool(parts.scheme in ("http", "https") and parts.netloc) and parts.netloc == headers.get("host")


def auth_dependencies(ctx: WebContext) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """The dependencies `current_actor` (any session; 401 without) and `staff_actor` (403 for others)."""

    async def current_actor(
        request: HttpRequest,
        bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_scheme)],
        _cookie_value: Annotated[str | None, Depends(cookie_scheme)],
    ) -> Actor:
        token = token_of(request, bearer)
        session = ctx.session(token)
        if session is None:
            raise ApiError(401, "log in first: POST /auth, then send the cookie or a Bearer token")
        by_cookie = bearer is None
        if by_cookie and request.method not in _SAFE_METHODS and not same_origin(
            request.headers, ctx.trusted_origins
        ):
            raise ApiError(403, "cross-site request refused: send it from the dashboard's own page")
        return session.actor

    async def staff_actor(actor: Annotated[Actor, Depends(current_actor)]) -> Actor:
        if not is_staff(actor):
            raise ApiError(403, "staff only: log in as staff")
        return actor

    return current_actor, staff_actor


def camera_or_staff(ctx: WebContext, request: HttpRequest, token: str | None) -> Actor:
    """The caller of /aruco and /camera: staff, or the camera by its token (?token=, Bearer, else the cookie).

    A wrong token counts against this client only; a patient's session is refused without counting
    as a guess; a cookie sent cross-site with a state-changing request is refused.
    """
    refusal = (f"{request.method} {request.url.path}: log in as staff, or send the camera token "
               "(`rdbot users camera-token`)")
    if token is None:
        token = request.cookies.get(COOKIE)
        cross = request.method not in _SAFE_METHODS and not same_origin(request.headers, ctx.trusted_origins)
        if token and cross:
            raise ApiError(403, "cross-site request refused: send it from the robot's own page")
    session = ctx.session(token)
    if session is not None:
        if is_staff(session.actor):
            return session.actor
        raise ApiError(401, refusal)  # a patient's session: not a guess at the camera token
    keys = [camera_key(request)]
    rate_check(ctx, keys)
    if token and ctx.accounts.verify_camera(token):
        return Actor(Role.SYSTEM, "camera")
    if token:
        ctx.limiter.failed(keys, ctx.clock())
    raise ApiError(401, refusal)
