"""POST /auth, POST /logout, GET /me: staff and patients log in and out."""

from typing import Annotated, Any, Literal

from fastapi import Depends, FastAPI, Query
from fastapi import Request as HttpRequest
from fastapi.responses import JSONResponse
from fastapi.security import HTTPAuthorizationCredentials
from starlette.exceptions import HTTPException as StarletteHTTPException

from rdbot.sites.spelling import room_spelling
from rdbot.vocab import Actor, Role, quoted
from rdbot.web.auth import COOKIE, auth_dependencies, bearer_scheme, same_origin, token_of
from rdbot.web.context import WebContext
from rdbot.web.limits import checked_secret, client_key
from rdbot.web.problems import PROBLEMS, ApiError, Problem
from rdbot.web.views import is_staff

_FIELD_MAX = {"user": 64, "pass": 256, "room": 32, "pin": 16}
"""The log-in form's fields and their longest values, in characters."""
_PAIRS = {Role.STAFF: ("user", "pass"), Role.PATIENT: ("room", "pin")}
_FORMS = ("application/x-www-form-urlencoded", "multipart/form-data")


def add_login_routes(app: FastAPI, ctx: WebContext) -> None:
    """Add /auth, /logout and /me."""
    current_actor, _staff = auth_dependencies(ctx)
    form_schema = {"requestBody": {"required": True, "content": {
        kind: {"schema": {"oneOf": [_pair_schema(pair) for pair in _PAIRS.values()]}} for kind in _FORMS
    }}}

    @app.post("/auth", tags=["log-in"], responses={**PROBLEMS, 503: {"model": Problem}},
              openapi_extra=form_schema)
    async def auth(
        request: HttpRequest,
        role: Annotated[Literal["staff", "patient"], Query(description="staff or patient")],
    ) -> JSONResponse:
        """Log in: staff send the form fields `user` and `pass`, patients `room` and `pin` (in the body only).

        The fields go with the role: `user`/`pass` for staff, `room`/`pin` for patients.
        503 with Retry-After when other log-ins are being checked; 429 after 5 failures.
        """
        if not same_origin(request.headers, ctx.trusted_origins):
            raise ApiError(403, "cross-site log-in refused: log in from the dashboard's own page")
        in_url = sorted(set(request.query_params) & set(_FIELD_MAX))
        if in_url:
            raise ApiError(400, f"send {', '.join(in_url)} as form fields in the request body, never in"
                           " the URL (proxies and logs keep URLs)")
        fields = await _form_fields(request)
        if role == Role.STAFF:
            actor, secret_ok = await _check_staff(ctx, request, fields)
        else:
            actor, secret_ok = await _check_patient(ctx, request, fields)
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


def _pair_schema(pair: tuple[str, str]) -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {k: {"type": "string", "minLength": 1, "maxLength": _FIELD_MAX[k]} for k in pair},
        "required": list(pair),
        "additionalProperties": False,
    }


async def _form_fields(request: HttpRequest) -> dict[str, str]:
    """The log-in form's fields, each checked as the schema states (known name, text, 1 to its maximum)."""
    kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if kind not in _FORMS:
        raise ApiError(400, "send the log-in as form fields (application/x-www-form-urlencoded or"
                       " multipart/form-data): user and pass, or room and pin")
    try:
        form = await request.form()
    except StarletteHTTPException:
        raise  # the body is over its size limit: 413
    except Exception as exc:  # python-multipart raises several types for a malformed body
        raise ApiError(400, f"unreadable form body ({quoted(str(exc), bare=True)}); send user/pass or"
                       " room/pin fields") from exc
    found = {}
    for key, value in form.multi_items():
        if key not in _FIELD_MAX:
            raise ApiError(400, f"unknown form field {quoted(key)}: send user and pass, or room and pin")
        if not isinstance(value, str):
            raise ApiError(400, f"form field {key}: expected text, got a file")
        if key in found or not 1 <= len(value) <= _FIELD_MAX[key]:
            raise ApiError(400, f"form field {key}: expected it once, 1 to {_FIELD_MAX[key]} characters")
        found[key] = value
    return found


async def _check_staff(
    ctx: WebContext, request: HttpRequest, fields: dict[str, str]
) -> tuple[Actor, bool]:
    if set(fields) != {"user", "pass"}:
        raise ApiError(400, "staff log-in needs the form fields `user` and `pass`, no others")
    user, password = fields["user"], fields["pass"]
    account_key = "staff:" + user
    keys = [client_key(request), account_key]
    ok = await checked_secret(ctx, keys, account_key, ctx.accounts.verify_staff, user, password)
    return Actor(Role.STAFF, user), ok


async def _check_patient(
    ctx: WebContext, request: HttpRequest, fields: dict[str, str]
) -> tuple[Actor, bool]:
    if set(fields) != {"room", "pin"}:
        raise ApiError(400, "patient log-in needs the form fields `room` and `pin`, no others")
    room, pin = fields["room"], fields["pin"]
    room = room_spelling(ctx.accounts.rooms, room)
    account_key = "room:" + room
    keys = [client_key(request), account_key]
    ok = await checked_secret(ctx, keys, account_key, ctx.accounts.verify_patient, room, pin)
    return Actor(Role.PATIENT, f"patient {room}", room), ok
