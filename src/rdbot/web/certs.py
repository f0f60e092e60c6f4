"""HTTPS for the robot: `rdbot certs make` writes a self-signed certificate, and `--tls CERT KEY`
(on `rdbot brain` and `rdbot sim`) is checked here before serving.

A phone's browser gives a page its camera only in a secure context, and a page from the ward's
network is secure only over HTTPS. The certificate names the robot (host names and IP addresses,
and always localhost/127.0.0.1), lasts 825 days (the most Apple accepts) and is its own authority
(CA:TRUE), so a phone can be told to trust it: install it as a CA certificate (Android), or as a
profile then "full trust" (iOS). The key is an ECDSA P-256 key, written readable by its owner only.
"""

from __future__ import annotations

import argparse
import datetime
import ipaddress
import os
import ssl
from pathlib import Path
from typing import Any

from rdbot.cli import CliError

VALID_DAYS = 825
CERT_FILE, KEY_FILE = "rdbot-cert.pem", "rdbot-key.pem"


def make_certificate(hosts: list[str], now: datetime.datetime) -> tuple[bytes, bytes]:
    """(certificate PEM, private key PEM) of a self-signed certificate for `hosts`, valid from `now`."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    names: list[x509.GeneralName] = []
    for host in dict.fromkeys([*hosts, "localhost", "127.0.0.1"]):
        try:
            names.append(x509.IPAddress(ipaddress.ip_address(host)))
        except ValueError:
            names.append(x509.DNSName(host))
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, f"R.D robot {hosts[0]}"),
                         x509.NameAttribute(NameOID.ORGANIZATION_NAME, "R.D delivery robot")])
    certificate = (
        x509.CertificateBuilder()
        .subject_name(subject).issuer_name(subject).public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=VALID_DAYS))
        .add_extension(x509.SubjectAlternativeName(names), critical=False)
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                     content_commitment=False, key_encipherment=False,
                                     data_encipherment=False, key_agreement=False, encipher_only=False,
                                     decipher_only=False), critical=True)
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    key_pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                serialization.NoEncryption())
    return certificate.public_bytes(serialization.Encoding.PEM), key_pem


def check_tls(tls: list[Path] | None) -> tuple[Path, Path] | None:
    """The `--tls CERT KEY` pair, checked by loading it as the server will; CliError in one line."""
    if tls is None:
        return None
    cert, key = tls
    for path in tls:
        if not path.is_file():
            raise CliError(f"--tls: {path}: no such file (make them with `rdbot certs make --host NAME`)")
    try:
        ssl.create_default_context(ssl.Purpose.CLIENT_AUTH).load_cert_chain(cert, key)
    except (ssl.SSLError, OSError) as exc:
        raise CliError(f"--tls {cert} {key}: not a certificate and its private key "
                       f"({exc.strerror or exc})") from None
    return cert, key


def tls_config(tls: tuple[Path, Path] | None) -> dict[str, str]:
    """uvicorn.Config's arguments for HTTPS with (certificate, key); none for HTTP."""
    return {} if tls is None else {"ssl_certfile": str(tls[0]), "ssl_keyfile": str(tls[1])}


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
    bad = [h for h in hosts if not _host_like(h)]
    if bad or not hosts:
        raise CliError(f"--host: expected a host name or an IP address, got {bad[0] if bad else '(empty)'!r}")
    folder = args.output if args.output is not None else default_data_dir() / "tls"
    cert_pem, key_pem = make_certificate(hosts, datetime.datetime.now(datetime.UTC))
    cert, key = folder / CERT_FILE, folder / KEY_FILE
    try:
        folder.mkdir(parents=True, exist_ok=True)
        cert.write_bytes(cert_pem)
        descriptor = os.open(key, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(descriptor, "wb") as out:
            out.write(key_pem)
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


def _host_like(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        return all(part and len(part) <= 63 and part.replace("-", "").isalnum() for part in host.split("."))
