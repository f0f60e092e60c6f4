"""POST /auth, POST /logout, GET /me: staff and patients log in and out."""

from typing import Annotated, Any

from fastapi import Depends, FastAPI, Query
from fastapi import Request as HttpRequest
from fastapi.responses import JSONResponse
from fastapi.security import HTTPAuthorizationCredentials

from rdbot.brain.api import Actor, Role
from rdbot.sites.spelling import room_spelling
from rdbot.web.auth import COOKIE, auth_dependencies, bearer_scheme, same_origin, token_of
from rdbot.web.context import WebContext
from rdbot.web.echo import quoted
from rdbot.web.limits import checked_secret, client_key
from rdbot.web.problems import PROBLEMS, ApiError
from rdbot.web.views import is_staff


def add_login_routes(app: FastAPI, ctx: WebContext) -> None:
    """Add /auth, /logout and /me."""
    current_actor, _staff = auth_dependencies(ctx)
    form_schema = {
        "requestBody": {
            "required": False,
            "content": {
                "application/x-www-form-urlencoded": {
                    "schema": {
                        "type": "object",
                        "properties": {k: {"type": "string"} for k in ("user", "pass", "room", "pin")},
                    }
                }
            },
        }
    }

    @app.post("/auth", tags=["log-in"], responses=PROBLEMS, openapi_extra=form_schema)
    async def auth(
        request: HttpRequest,
        role: Annotated[str, Query(description="staff or patient")],
        user: Annotated[str | None, Query(description="staff user name")] = None,
        password: Annotated[str | None, Query(alias="pass", description="staff password")] = None,
        room: Annotated[str | None, Query(description="patient's room, e.g. F-024")] = None,
        pin: Annotated[str | None, Query(description="patient's PIN")] = None,
    ) -> JSONResponse:
        """Log in: staff send `user` and `pass`, patients `room` and `pin` (form fields or query)."""
        if not same_origin(request.headers, ctx.trusted_origins):
            raise ApiError(403, "cross-site log-in refused: log in from the dashboard's own page")
        fields = {"user": user, "pass": password, "room": room, "pin": pin}
        fields.update(await _form_fields(request))
        if role == Role.STAFF:
            actor, secret_ok = await _check_staff(ctx, request, fields)
        elif role == Role.PATIENT:
            actor, secret_ok = await _check_patient(ctx, request, fields)
        else:
            raise ApiError(400, f"role must be staff or patient, got {quoted(role)}")
        if not secret_ok:
            raise ApiError(401, "wrong user name or password" if role == Role.STAFF else "wrong room or PIN")
        session = ctx.sessions.open(actor, ctx.clock())
        body = {"ok": True, "token": session.token, "role": actor.role.value, "name": actor.name}
        if actor.room is not None:
            body["room"] = actor.room
        response = JSONResponse(body)
        response.set_cookie(
            COOKIE, session.token, max_age=int(session.expires_at - ctx.clock()), httponly=True,
            samesite="strict", secure=request.url.scheme == "https", path="/",
        )
        return response

    @app.post("/logout", tags=["log-in"], responses=PROBLEMS)
    async def logout(
        request: HttpRequest,
        bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer_scheme)],
        _actor: Annotated[Actor, Depends(current_actor)],
    ) -> JSONResponse:
        """End the session: its token stops working and its sockets close."""
        token = token_of(request, bearer)
        if token:
            ctx.sessions.close(token)
        response = JSONResponse({"ok": True})
        response.delete_cookie(COOKIE, path="/", httponly=True, samesite="strict")
        return response

    @app.get("/me", tags=["log-in"], responses=PROBLEMS)
    async def me(actor: Annotated[Actor, Depends(current_actor)]) -> dict[str, Any]:
        """Who is logged in, whether this is a simulation; staff: the demonstration defaults in force.

        `warnings` says it in a sentence, `defaults` lists it for the page to say in its language:
        `{"staff": [user names], "pin_rooms": number of rooms}`.
        """
        body: dict[str, Any] = {"ok": True, "role": actor.role.value, "name": actor.name,
                                "room": actor.room, "simulation": ctx.service.simulation}
        defaults = ctx.accounts.defaults_in_force()
        if is_staff(actor):
            body["warnings"] = [f"demonstration defaults in force ({', '.join(defaults)}):"
                                " change them with `rdbot users`"] if defaults else []
            body["defaults"] = {"staff": ctx.accounts.default_staff(),
                                "pin_rooms": len(ctx.accounts.default_pin_rooms())}
        return body


async def _form_fields(request: HttpRequest) -> dict[str, str]:
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind not in ("application/x-www-form-urlencoded", "multipart/form-data"):
        return {}
    try:
        form = await request.form()
    except Exception as exc:  # python-multipart raises several types for a malformed body
        raise ApiError(400, f"unreadable form body ({exc}); send user/pass or room/pin fields") from exc
    found = {}
    for key in ("user", "pass", "room", "pin"):
        value = form.get(key)
        if value is not None and not isinstance(value, str):
            raise ApiError(400, f"form field {key}: expected text, got a file")
        if value is not None:
            found[key] = value
    return found


async def _check_staff(
    ctx: WebContext, request: HttpRequest, fields: dict[str, str | None]
) -> tuple[Actor, bool]:
    user, password = fields["user"], fields["pass"]
    if not user or password is None:
        raise ApiError(400, "staff log-in needs the fields `user` and `pass`")
    account_key = "staff:" + user
    keys = [client_key(request), account_key]
    ok = await checked_secret(ctx, keys, account_key, ctx.accounts.verify_staff, user, password)
    return Actor(Role.STAFF, user), ok


async def _check_patient(
    ctx: WebContext, request: HttpRequest, fields: dict[str, str | None]
) -> tuple[Actor, bool]:
    room, pin = fields["room"], fields["pin"]
    if not room or pin is None:
        raise ApiError(400, "patient log-in needs the fields `room` and `pin`")
    room = room_spelling(ctx.accounts.rooms, room)
    account_key = "room:" + room
    keys = [client_key(request), account_key]
    ok = await checked_secret(ctx, keys, account_key, ctx.accounts.verify_patient, room, pin)
    return Actor(Role.PATIENT, f"patient {room}", room), ok
