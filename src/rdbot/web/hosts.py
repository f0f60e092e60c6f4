"""Which Host headers the dashboard answers, against DNS rebinding (Starlette's TrustedHostMiddleware).

A page of evil.example whose name is made to resolve to the robot would reach it with
`Host: evil.example` and a matching `Origin`, passing the same-origin check: only a list of the
names the robot is really reached by stops it. `allowed_hosts` builds that list: the served
address (every address of the machine when serving on all of them), `localhost`, the loopback
addresses, the machine's host names, the TLS certificate's names, and what the operator adds
(`--allowed-host`). A request with any other Host gets a 400 Problem saying so.
"""

import contextlib
import ipaddress
import socket
import ssl
from collections.abc import Iterable, Sequence
from pathlib import Path

from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from rdbot.vocab import quoted
from rdbot.web.problems import problem

LOCAL_HOSTS = ("localhost", "127.0.0.1", "[::1]")
ANY_ADDRESS = ("", "0.0.0.0", "::")
_SEND = "rdbot.send"  # the scope key carrying the real `send` past the guard


def allowed_hosts(
    served_host: str, extra: Iterable[str] = (), certificate_names: Iterable[str] = ()
) -> list[str]:
    """The Host names to answer when serving on `served_host`, plus `extra` and `certificate_names`.

    `certificate_names` is the hook for TLS: the DNS names (and addresses) of the certificate served.
    """
    names = [*LOCAL_HOSTS, *machine_names()]
    if served_host in ANY_ADDRESS:
        names += machine_addresses()
    else:
        names.append(served_host)
    names += [*certificate_names, *extra]
    return list(dict.fromkeys(host_pattern(name) for name in names if name))


def host_pattern(name: str) -> str:
    """`name` as the Host header shows it: lower case, an IPv6 address in brackets."""
    name = name.strip().lower()
    with contextlib.suppress(ValueError):
        if ipaddress.ip_address(name).version == 6:
            return f"[{name}]"
    return name


def certificate_names(cert_file: Path) -> tuple[str, ...]:
    """The DNS names and IP addresses a PEM certificate is for (its subjectAltName, else its CN).

    The hook for TLS: `Exposure(tls_names=certificate_names(cert))` answers them. Raises
    ValueError naming the file when it is not a readable PEM certificate.
    """
    try:
        decoded = ssl._ssl._test_decode_cert(str(cert_file))  # type: ignore[attr-defined]  # no public API
    except (ssl.SSLError, OSError) as exc:
        raise ValueError(f"{cert_file}: not a readable PEM certificate ({exc})") from None
    names = [value for kind, value in decoded.get("subjectAltName", ()) if kind in ("DNS", "IP Address")]
    if not names:
        names = [value for rdn in decoded.get("subject", ()) for key, value in rdn if key == "commonName"]
    return tuple(dict.fromkeys(n.strip() for n in names))


def machine_names() -> list[str]:
    """The machine's host names (short and fully qualified)."""
    return [n for n in dict.fromkeys((socket.gethostname(), socket.getfqdn())) if n]


def machine_addresses() -> list[str]:
    """The machine's addresses it knows now: those of its host name and those of its default routes."""
    found: list[str] = []
    with contextlib.suppress(OSError):
        found += [str(info[4][0]) for info in socket.getaddrinfo(socket.gethostname(), None)]
    for family, probe in ((socket.AF_INET, "192.0.2.1"), (socket.AF_INET6, "2001:db8::1")):
        with contextlib.suppress(OSError), socket.socket(family, socket.SOCK_DGRAM) as udp:
            udp.connect((probe, 9))  # a UDP connect sends nothing: it only picks the route's address
            found.append(str(udp.getsockname()[0]))
    return list(dict.fromkeys(found))


class TrustedHosts:
    """Starlette's TrustedHostMiddleware over `app`; a refused HTTP request gets a Problem saying why."""

    def __init__(self, app: ASGIApp, hosts: Sequence[str]):
        self._app = app
        self._guard = TrustedHostMiddleware(self._admitted, allowed_hosts=list(hosts), www_redirect=False)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "websocket":
            await self._guard({**scope, _SEND: send}, receive, send)  # refused: HTTP 400 before the upgrade
            return
        if scope["type"] != "http":
            await self._app(scope, receive, send)
            return
        refused = False

        async def refuse(_message: Message) -> None:
            nonlocal refused
            if not refused:
                refused = True
                host = dict(scope["headers"]).get(b"host", b"").decode("latin-1")
                msg = (f"Host {quoted(host)} is not a name of this robot: open the dashboard by its address,"
                       f" or start it with --allowed-host {quoted(host.rsplit(':', 1)[0], bare=True)}")
                await problem(400, msg)(scope, receive, send)

        await self._guard({**scope, _SEND: send}, receive, refuse)

    async def _admitted(self, scope: Scope, receive: Receive, _send: Send) -> None:
        await self._app(scope, receive, scope[_SEND])
