"""HTTPS for the robot: the self-signed certificate `rdbot certs make` writes, and the check of the
`--tls CERT KEY` pair (on `rdbot brain` and `rdbot sim`) before serving (the commands: rdbot.cli.certs).

A phone's browser gives a page its camera only in a secure context, and a page from the ward's
network is secure only over HTTPS. The certificate names the robot (host names and IP addresses,
and always localhost/127.0.0.1), lasts 825 days (the most Apple accepts) and is its own authority
(CA:TRUE), so a phone can be told to trust it: install it as a CA certificate (Android), or as a
profile then "full trust" (iOS). The key is an ECDSA P-256 key, written readable by its owner only.
"""

from __future__ import annotations

import datetime
import errno
import ipaddress
import os
import ssl
from pathlib import Path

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


def check_pair(cert: Path, key: Path) -> None:
    """Load the certificate and its key as the server will: FileNotFoundError naming a missing file,
    another OSError (ssl.SSLError among them) if they are not a certificate and its key."""
    for path in (cert, key):
        if not path.is_file():
            raise FileNotFoundError(errno.ENOENT, "no such file", str(path))
    ssl.create_default_context(ssl.Purpose.CLIENT_AUTH).load_cert_chain(cert, key)


def write_certificate(folder: Path, hosts: list[str], now: datetime.datetime) -> tuple[Path, Path]:
    """Write a new self-signed certificate for `hosts` and its key (readable by its owner only) in
    `folder`, created if missing; their paths. OSError if they cannot be written."""
    cert_pem, key_pem = make_certificate(hosts, now)
    cert, key = folder / CERT_FILE, folder / KEY_FILE
    folder.mkdir(parents=True, exist_ok=True)
    cert.write_bytes(cert_pem)
    descriptor = os.open(key, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(descriptor, "wb") as out:
        out.write(key_pem)
    return cert, key


def is_host_like(host: str) -> bool:
    """Whether `host` is an IP address or reads as a host name (dot-separated labels of letters,
    digits and hyphens)."""
    try:
        ipaddress.ip_address(host)
        return True
    except ValueError:
        return all(part and len(part) <= 63 and part.replace("-", "").isalnum() for part in host.split("."))


def tls_config(tls: tuple[Path, Path] | None) -> dict[str, str]:
    """uvicorn.Config's arguments for HTTPS with (certificate, key); none for HTTP."""
    return {} if tls is None else {"ssl_certfile": str(tls[0]), "ssl_keyfile": str(tls[1])}
