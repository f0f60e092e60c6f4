"""HTTPS for phones: `rdbot certs make` writes a certificate a client can verify, and `rdbot sim --tls`
serves with it; bad --tls and --camera-file values are refused at start in one line."""

from __future__ import annotations

import json
import os
import pty
import re
import signal
import socket
import ssl
import subprocess
import sys
import urllib.request

from cryptography import x509
from test_web_sim_command import _banner_of

from rdbot.cli import main


def _make(tmp_path, capsys, *hosts: str):
    argv = ["certs", "make", "-o", str(tmp_path / "tls")]
    for host in hosts:
        argv += ["--host", host]
    assert main(argv) == 0
    return tmp_path / "tls" / "rdbot-cert.pem", tmp_path / "tls" / "rdbot-key.pem", capsys.readouterr().out


def test_the_certificate_names_the_robot_and_says_how_to_trust_it(tmp_path, capsys):
    cert, key, printed = _make(tmp_path, capsys, "robot.ward-3.local", "192.168.1.50")
    assert oct(key.stat().st_mode & 0o777) == "0o600"
    loaded = x509.load_pem_x509_certificate(cert.read_bytes())
    names = loaded.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert set(names.get_values_for_type(x509.DNSName)) == {"robot.ward-3.local", "localhost"}
    assert {str(ip) for ip in names.get_values_for_type(x509.IPAddress)} == {"192.168.1.50", "127.0.0.1"}
    assert loaded.extensions.get_extension_for_class(x509.BasicConstraints).value.ca is True
    assert (loaded.not_valid_after_utc - loaded.not_valid_before_utc).days == 825
    assert f"--tls {cert} {key}" in printed and "Android:" in printed and "iPhone:" in printed
    assert "https://robot.ward-3.local:8080/camera" in printed


def test_rdbot_sim_serves_https_that_the_certificate_verifies(tmp_path, capsys):
    cert, key, _ = _make(tmp_path, capsys, "127.0.0.1")
    env = {**os.environ, "XDG_DATA_HOME": str(tmp_path)}
    process = subprocess.Popen([sys.executable, "-m", "rdbot", "sim", "--port", "0", "--people", "0", "--tls",
                                str(cert), str(key)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                               text=True, env=env)
    try:
        shown = _banner_of(process)
        url = re.search(r"dashboard: (https://127\.0\.0\.1:\d+/)", shown)
        assert url, shown
        assert f"camera:    {url.group(1)}camera" in shown
        context = ssl.create_default_context(cafile=str(cert))  # verifies the chain and the host name
        with urllib.request.urlopen(url.group(1) + "health", context=context, timeout=30) as answer:
            assert json.loads(answer.read())["ok"] is True
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=60)


def test_bad_tls_and_camera_files_are_refused_at_start(tmp_path, capsys):
    cert, key, _ = _make(tmp_path, capsys, "robot")
    other_cert, other_key, _ = _make(tmp_path / "other", capsys, "robot")
    data = ["--data", str(tmp_path / "data"), "--port", "0"]
    assert main(["sim", *data, "--tls", str(cert), str(tmp_path / "none.pem")]) == 2
    assert "none.pem: no such file (make them with `rdbot certs make" in capsys.readouterr().err
    assert main(["sim", *data, "--tls", str(cert), str(other_key)]) == 2
    assert "not a certificate and its private key" in capsys.readouterr().err
    bad = tmp_path / "camera.toml"
    bad.write_text("[camera]\nwidth = 640\nheight = 0\nfx = 500\nfy = 500\ncx = 320\ncy = 240\n")
    assert main(["sim", *data, "--camera-file", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "camera height: expected whole pixels from 16 to 16384, got 0" in err and err.count("\n") == 1
    master, slave = pty.openpty()
    try:
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            free = str(probe.getsockname()[1])
        serial = ["--serial", os.ttyname(slave), "--data", str(tmp_path / "data"), "--port", free]
        assert main(["brain", *serial, "--tls", str(other_cert), str(key)]) == 2
        assert "not a certificate and its private key" in capsys.readouterr().err
    finally:
        os.close(master)
        os.close(slave)
    assert main(["certs", "make", "--host", "not a host!", "-o", str(tmp_path)]) == 2
    assert "--host: expected a host name or an IP address" in capsys.readouterr().err
