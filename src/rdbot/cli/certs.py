"""`rdbot certs make` (the robot's self-signed HTTPS certificate) and the `--tls CERT KEY` option of
the serving commands; the certificate itself is rdbot.web.certs'."""

from __future__ import annotations

import argparse
import datetime
from pathlib import Path
from typing import Any

from rdbot.cli.errors import CliError
from rdbot.web.certs import VALID_DAYS, check_pair, is_host_like, write_certificate


def check_tls(tls: list[Path] | None) -> tuple[Path, Path] | None:
    """The `--tls CERT KEY` pair, checked by loading it as the server will; CliError in one line."""
    if tls is None:
        return None
    cert, key = tls
    try:
        check_pair(cert, key)
    except FileNotFoundError as exc:
        raise CliError(f"--tls: {exc.filename}: no such file (make them with `rdbot certs make --host NAME`)"
                       ) from None
    except OSError as exc:
        raise CliError(f"--tls {cert} {key}: not a certificate and its private key "
                       f"({exc.strerror or exc})") from None
    return cert, key


def add_tls_option(parser: argparse.ArgumentParser) -> None:
    """`--tls CERT KEY` on a serving command."""
    parser.add_argument("--tls", nargs=2, type=Path, default=None, metavar=("CERT", "KEY"),
                        help="serve HTTPS with this certificate and key (`rdbot certs make`): phones need it "
                        "for their camera")


def register(subparsers: Any) -> None:
    """Add `rdbot certs make`."""
    certs = subparsers.add_parser("certs", help="the robot's HTTPS certificate (a phone's camera needs it)",
                                  description="Make the robot's self-signed HTTPS certificate.")
    verbs = certs.add_subparsers(title="certs commands", metavar="CERTS_COMMAND", required=True)
    make = verbs.add_parser("make", help="write a self-signed certificate and key for the robot",
                            description="Write a self-signed certificate (and its key) naming the robot, "
                            "then say how to serve it and how to trust it on a phone.")
    make.add_argument("--host", action="append", required=True, metavar="NAME/IP",
                      help="the robot's host name or IP address on the ward's network (repeat for more)")
    make.add_argument("-o", "--output", type=Path, default=None, metavar="DIR",
                      help="folder to write rdbot-cert.pem and rdbot-key.pem in (default DATA/tls)")
    make.set_defaults(run=_run_make)


def _run_make(args: argparse.Namespace) -> int:
    from rdbot.web.accounts import default_data_dir

    hosts = [h.strip() for h in args.host if h.strip()]
    bad = [h for h in hosts if not is_host_like(h)]
    if bad or not hosts:
        raise CliError(f"--host: expected a host name or an IP address, got {bad[0] if bad else '(empty)'!r}")
    folder = args.output if args.output is not None else default_data_dir() / "tls"
    try:
        cert, key = write_certificate(folder, hosts, datetime.datetime.now(datetime.UTC))
    except OSError as exc:
        raise CliError(f"{folder}: cannot write the certificate: {exc.strerror or exc}") from None
    url = f"https://{hosts[0] if ':' not in hosts[0] else f'[{hosts[0]}]'}:8080"
    print("\n".join([
        f"wrote {cert} (certificate for {', '.join(hosts)}, valid {VALID_DAYS} days)",
        f"  and {key} (its private key: keep it on the robot)",
        f"serve HTTPS:   rdbot brain --serial PORT --host 0.0.0.0 --tls {cert} {key}",
        f"               (or rdbot sim --host 0.0.0.0 --tls {cert} {key})",
        f"trust it on the phone (once): copy {cert.name} to the phone (e-mail, USB, a file share), then",
        "  Android: Settings > Security > Encryption & credentials > Install a certificate > CA certificate",
        "  iPhone:  open the file, Settings > Profile downloaded > Install; then Settings > General >",
        "           About > Certificate Trust Settings > turn on full trust for it",
        f"then open {url}/camera on the phone (staff log-in, or ?token= from `rdbot users camera-token`)",
    ]))
    return 0
