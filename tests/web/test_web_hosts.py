"""DNS rebinding and forged client addresses, against a real uvicorn (issue 12, findings 3-4)."""

import argparse
import json
import shutil
import socket
import subprocess
from pathlib import Path

import pytest
import websockets.sync.client
from websockets.exceptions import InvalidStatus

from conftest import FAST_KDF, ROOMS, RealServer, WardService, request
from rdbot.cli import CliError
from rdbot.cli.options import add_exposure_args, exposure_from_args
from rdbot.web.accounts import open_accounts
from rdbot.web.app import create_app
from rdbot.web.hosts import allowed_hosts, certificate_names
from rdbot.web.serving import LOCAL, Exposure

STAFF = {"user": "admin", "pass": "robot2024"}


def _served(tmp_path: Path, exposure: Exposure = LOCAL) -> RealServer:
    app = create_app(WardService(), open_accounts(tmp_path, ROOMS, FAST_KDF),
                     allowed_hosts=exposure.hosts("127.0.0.1"))
    return RealServer(app, exposure=exposure)


def test_a_log_in_under_a_foreign_host_name_is_refused_even_with_a_matching_origin(tmp_path: Path):
    with _served(tmp_path) as server:
        rebound = f"evil.example:{server.port}"
        status, body = request(server.port, "POST", "/auth?role=staff", form=STAFF,
                               headers={"Host": rebound, "Origin": f"http://{rebound}"})
        assert status == 400, body
        problem = json.loads(body)
        assert problem["ok"] is False
        assert "evil.example" in problem["msg"] and "--allowed-host" in problem["msg"]
        assert "token" not in body
        for name in ("127.0.0.1", "localhost", socket.gethostname()):
            host = f"{name}:{server.port}"
            assert request(server.port, "POST", "/auth?role=staff", form=STAFF,
                           headers={"Host": host, "Origin": f"http://{host}"})[0] == 200, host


def test_a_socket_under_a_foreign_host_name_is_refused(tmp_path: Path):
    with _served(tmp_path) as server:
        token = json.loads(request(server.port, "POST", "/auth?role=staff", form=STAFF)[1])["token"]
        url = f"ws://127.0.0.1:{server.port}/ws?token={token}"
        with pytest.raises(InvalidStatus) as refused:
            websockets.sync.client.connect(url, additional_headers={"Host": "evil.example"})
        assert refused.value.response.status_code == 400
        with websockets.sync.client.connect(url) as ws:
            assert json.loads(ws.recv())["action"] == "hello"


def test_an_allowed_host_is_answered(tmp_path: Path):
    with _served(tmp_path, Exposure(allowed_hosts=("robot.ward-3.example",))) as server:
        host = f"robot.ward-3.example:{server.port}"
        assert request(server.port, "POST", "/auth?role=staff", form=STAFF,
                       headers={"Host": host, "Origin": f"http://{host}"})[0] == 200


def _lock_out(port: int, source: str) -> None:
    for _ in range(5):
        assert request(port, "POST", "/auth?role=staff", form={"user": "admin", "pass": "no"},
                       source=source)[0] == 401
    assert request(port, "POST", "/auth?role=staff", form=STAFF, source=source)[0] == 429


def test_a_locked_out_client_cannot_claim_another_address(tmp_path: Path):
    with _served(tmp_path) as server:
        _lock_out(server.port, "127.0.0.1")  # uvicorn's default believes X-Forwarded-For from 127.0.0.1
        status, _ = request(server.port, "POST", "/auth?role=staff", form=STAFF, source="127.0.0.1",
                            headers={"X-Forwarded-For": "10.9.9.9"})
        assert status == 429


def test_the_named_proxy_is_believed_and_no_one_else(tmp_path: Path):
    with _served(tmp_path, Exposure(proxy="127.0.0.6")) as server:
        behind = {"X-Forwarded-For": "10.1.1.1"}
        for _ in range(5):
            assert request(server.port, "POST", "/auth?role=staff", form={"user": "nurse", "pass": "no"},
                           source="127.0.0.6", headers=behind)[0] == 401
        # the proxy's client 10.1.1.1 is locked out; another client behind the same proxy is not
        assert request(server.port, "POST", "/auth?role=staff", form=STAFF, source="127.0.0.6",
                       headers=behind)[0] == 429
        assert request(server.port, "POST", "/auth?role=staff", form=STAFF, source="127.0.0.6",
                       headers={"X-Forwarded-For": "10.1.1.2"})[0] == 200
        # a client that is not the proxy claims nothing
        _lock_out(server.port, "127.0.0.7")
        assert request(server.port, "POST", "/auth?role=staff", form=STAFF, source="127.0.0.7",
                       headers={"X-Forwarded-For": "10.1.1.3"})[0] == 429


def test_the_default_host_list_names_the_served_address_and_the_machine():
    names = allowed_hosts("192.168.4.20", extra=["Robot.Example"], certificate_names=["robot.ward.example"])
    assert {"localhost", "127.0.0.1", "[::1]", "192.168.4.20", "robot.example", "robot.ward.example",
            socket.gethostname().lower()} <= set(names)
    assert "[fe80::1]" in allowed_hosts("fe80::1")
    assert "127.0.0.1" in allowed_hosts("0.0.0.0")


@pytest.mark.parametrize(("flags", "expected"), [
    (["--allowed-host", "Robot.Example", "--allowed-host", "*.ward.example"],
     Exposure(("robot.example", "*.ward.example"))),
    (["--allowed-host", "[fe80::1]", "--proxy", "10.0.0.5, 10.0.1.0/24"],
     Exposure(("fe80::1",), "10.0.0.5,10.0.1.0/24")),
])
def test_the_flags_make_an_exposure(flags, expected):
    parser = argparse.ArgumentParser()
    add_exposure_args(parser)
    exposure = exposure_from_args(parser.parse_args(flags))
    assert exposure == expected


@pytest.mark.parametrize(("flags", "named"), [
    (["--allowed-host", "http://robot.example"], "--allowed-host"),
    (["--allowed-host", "robot.example:8080"], "--allowed-host"),
    (["--proxy", "the-proxy"], "--proxy"),
])
def test_a_bad_flag_is_a_one_line_error_naming_it(flags, named):
    parser = argparse.ArgumentParser()
    add_exposure_args(parser)
    with pytest.raises(CliError, match=named):
        exposure_from_args(parser.parse_args(flags))


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command")
def test_a_tls_certificates_names_are_answered(tmp_path: Path):
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=robot", "-addext", "subjectAltName=DNS:robot-3.ward.example,IP:10.0.0.9",
                    "-keyout", str(key), "-out", str(cert)], check=True, capture_output=True)
    names = certificate_names(cert)
    assert names == ("robot-3.ward.example", "10.0.0.9")
    hosts = Exposure(tls_names=names).hosts("127.0.0.1")
    assert "robot-3.ward.example" in hosts and "10.0.0.9" in hosts
    with pytest.raises(ValueError, match="not a readable PEM certificate"):
        certificate_names(key)
