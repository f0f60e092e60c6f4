"""The security headers on every HTTP response (a lighter policy for the /docs and /redoc pages)."""

from __future__ import annotations

from starlette.types import ASGIApp, Message, Receive, Scope, Send

_SECURITY_HEADERS = [
    (b"content-security-policy", b"default-src 'self'; img-src 'self' data:; object-src 'none'; "
     b"frame-ancestors 'none'; base-uri 'none'; form-action 'self'"),
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"no-referrer"),
]
# /docs and /redoc run an inline start-up script; their assets are served here (fastapi-offline), no CDN
_DOCS_CSP = b"default-src 'self' 'unsafe-inline'; img-src 'self' data:; worker-src 'self' blob:"


class SecurityHeaders:
    """Adds the security headers to every HTTP response (a lighter Docs policy for /docs)."""

    def __init__(self, app: ASGIApp):
        self._app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self._app(scope, receive, send)
            return
        docs = scope["path"] in ("/docs", "/docs/oauth2-redirect", "/redoc")

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                for name, value in _SECURITY_HEADERS:
                    if docs and name == b"content-security-policy":
                        value = _DOCS_CSP
                    headers.append((name, value))
                message = {**message, "headers": headers}
            await send(message)

        await self._app(scope, receive, send_with_headers)
