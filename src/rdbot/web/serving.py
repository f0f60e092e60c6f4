"""How the dashboard is served: the Host names it answers, the proxy it trusts, uvicorn's settings.

`rdbot sim` and `rdbot brain` take `--allowed-host` (repeatable) and `--proxy` (`allowed_host`,
`proxy_addresses`), then build the app and its server from the one `Exposure`:

    app = create_app(service, accounts, allowed_hosts=exposure.hosts(host))
    server = uvicorn.Server(server_config(app, host, port, exposure))

Proxy headers (X-Forwarded-For, X-Forwarded-Proto) are ignored unless `proxy` names the proxy
that sends them: otherwise any local client could claim another address and escape the log-in
limiter. With TLS (`--tls CERT KEY`), `exposure.with_certificate((CERT, KEY))` also answers the
certificate's names, and `rdbot.web.certs.tls_config` hands the files to `server_config`.
"""

import dataclasses
import ipaddress
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

_HOST_NAME = re.compile(r"(\*\.)?[a-z0-9]([a-z0-9-]*[a-z0-9])?(\.[a-z0-9]([a-z0-9-]*[a-z0-9])?)*")


@dataclass(frozen=True, slots=True)
class Exposure:
    """Who reaches the dashboard and how.

    `allowed_hosts`: Host names answered besides the defaults (`--allowed-host`; "*" turns the
    check off). `proxy`: the address (or comma-separated addresses or networks) of the reverse
    proxy whose X-Forwarded-* headers are believed (`--proxy`); None believes none. `tls_names`:
    the served certificate's names, answered too.
    """

    allowed_hosts: tuple[str, ...] = ()
    proxy: str | None = None
    tls_names: tuple[str, ...] = ()

    def hosts(self, served_host: str) -> list[str]:
        """The Host names to answer when serving on `served_host`."""
        from rdbot.web.hosts import allowed_hosts

        return allowed_hosts(served_host, self.allowed_hosts, self.tls_names)

    def with_certificate(self, tls: tuple[Path, Path] | None) -> "Exposure":
        """This exposure, also answering the names of the certificate served (`--tls CERT KEY`), if any."""
        if tls is None:
            return self
        from rdbot.web.hosts import certificate_names

        return dataclasses.replace(self, tls_names=certificate_names(tls[0]))


LOCAL = Exposure()
"""The default: the served address and the machine's own names, no proxy."""


def server_config(app: Any, host: str, port: int, exposure: Exposure, **options: Any) -> Any:
    """uvicorn's Config for the dashboard: proxy headers only from `exposure.proxy`, messages capped."""
    import uvicorn

    from rdbot.web.socket import MAX_WS_MESSAGE_BYTES

    settings = {
        "log_level": "warning",
        "proxy_headers": exposure.proxy is not None,
        "forwarded_allow_ips": exposure.proxy,
        "ws_max_size": MAX_WS_MESSAGE_BYTES,
        **options,
    }
    return uvicorn.Config(app, host=host, port=port, **settings)


def allowed_host(name: str) -> str:
    """One `--allowed-host` value, in the form the Host check compares (lower case, an address bare);
    ValueError saying what is expected."""
    text = name.strip().lower()
    if text == "*" or _HOST_NAME.fullmatch(text):
        return text
    try:
        return str(ipaddress.ip_address(text.strip("[]")))
    except ValueError:
        raise ValueError(
            f"must be a host name or address as a browser's address bar shows it, without "
            f"scheme or port (e.g. robot.ward-3.example, 192.168.1.20, *.ward-3.example), got {name!r}"
        ) from None


def proxy_addresses(value: str) -> str:
    """The `--proxy` value (addresses or networks separated by commas) in the form uvicorn takes;
    ValueError saying what is expected."""
    parts = [part.strip() for part in value.split(",")]
    try:
        return ",".join(str(ipaddress.ip_network(p, strict=False) if "/" in p else ipaddress.ip_address(p))
                        for p in parts)
    except ValueError:
        raise ValueError(
            f"must be the reverse proxy's address (e.g. 127.0.0.1, or 10.0.0.5,10.0.0.6),"
            f" got {value!r}"
        ) from None
