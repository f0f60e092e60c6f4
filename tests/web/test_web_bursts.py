"""Log-in bursts and the camera lock-out, against a real uvicorn with parallel clients (issue 12, 1-2).

Loopback has the whole 127.0.0.0/8: each client address is a different source address.
"""

import http.client
import json
import threading
import time
import urllib.parse
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from conftest import FAST_KDF, ROOMS, RealServer, WardService, request
from rdbot.web.accounts import ScryptParams, open_accounts
from rdbot.web.app import create_app
from rdbot.web.limits import HASH_SLOTS

MIB = 2**20


class CountingAccounts:
    """The real Accounts, counting the secrets that reach the hash and the most hashed at once."""

    def __init__(self, accounts: Any):
        self._accounts = accounts
        self._lock = threading.Lock()
        self._running = 0
        self.hashed = 0
        self.most_at_once = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._accounts, name)

    def _counted(self, verify: Callable[[str, str], bool], name: str, secret: str) -> bool:
        with self._lock:
            self.hashed += 1
            self._running += 1
            self.most_at_once = max(self.most_at_once, self._running)
        try:
            return verify(name, secret)
        finally:
            with self._lock:
                self._running -= 1

    def verify_staff(self, user: str, password: str) -> bool:
        return self._counted(self._accounts.verify_staff, user, password)

    def verify_patient(self, room: str, pin: str) -> bool:
        return self._counted(self._accounts.verify_patient, room, pin)


def burst(port: int, tries: list[tuple[str, dict[str, str]]], path: str = "/auth?role=patient") -> list[int]:
    """Send every (source, form) at once: each on its own connection, all released by one barrier."""
    barrier = threading.Barrier(len(tries))
    statuses: list[int] = [0] * len(tries)

    def one(i: int, source: str, form: dict[str, str]) -> None:
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=120, source_address=(source, 0))
        connection.connect()
        barrier.wait()
        connection.request("POST", path, body=urllib.parse.urlencode(form),
                           headers={"Content-Type": "application/x-www-form-urlencoded"})
        statuses[i] = connection.getresponse().status
        connection.close()

    threads = [threading.Thread(target=one, args=(i, *t)) for i, t in enumerate(tries)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return statuses


def _rss() -> int:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096


class RssPeak:
    """The highest resident size of this process (the server runs in it) while in the block."""

    def __init__(self) -> None:
        self.before = self.peak = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def _sample(self) -> None:
        while not self._stop.is_set():
            self.peak = max(self.peak, _rss())
            time.sleep(0.002)

    def __enter__(self) -> "RssPeak":
        self.before = self.peak = _rss()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()


@pytest.fixture
def counted(tmp_path: Path) -> CountingAccounts:
    return CountingAccounts(open_accounts(tmp_path, ROOMS))  # the real cost: scrypt n=2^15, ~32 MB a hash


def test_bursts_of_parallel_wrong_pins_reach_the_hash_at_most_five_times(counted):
    wrong = [("127.0.0.2", {"room": "F-024", "pin": "1111"})] * 30
    with RealServer(create_app(WardService(), counted)) as server:  # type: ignore[arg-type]
        seen: Counter[int] = Counter()
        for _ in range(10):  # burst after burst, until the limiter refuses them all
            counts = Counter(burst(server.port, wrong))
            seen += counts
            assert counted.hashed <= 5, (counted.hashed, seen)
            if set(counts) == {429}:
                break
        assert counted.hashed == 5 and seen[401] == 5 and set(seen) <= {401, 429, 503}, seen
        assert counted.most_at_once <= HASH_SLOTS
        # the right PIN after the bursts: the client has used its five tries
        assert request(server.port, "POST", "/auth?role=patient", form={"room": "F-024", "pin": "0024"},
                       source="127.0.0.2")[0] == 429


def test_a_burst_from_many_clients_keeps_the_servers_memory_bounded(counted):
    params = ScryptParams()
    per_hash = 128 * params.r * params.n  # what one scrypt holds while it runs (32 MiB)
    tries = [(f"127.0.1.{i}", {"user": f"nobody-{i}", "pass": "guess"}) for i in range(1, 41)]
    with RealServer(create_app(WardService(), counted)) as server, RssPeak() as rss:  # type: ignore[arg-type]
        statuses = burst(server.port, tries, path="/auth?role=staff")
    grown = rss.peak - rss.before
    assert grown < (HASH_SLOTS + 4) * per_hash, f"grew {grown / MIB:.0f} MiB for {len(tries)} log-ins"
    assert set(statuses) <= {401, 503}, Counter(statuses)
    assert 1 <= counted.most_at_once <= HASH_SLOTS


def test_a_client_failing_camera_tokens_locks_out_only_itself(tmp_path: Path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    token = accounts.new_camera_token()
    with RealServer(create_app(WardService(), accounts)) as server:
        for _ in range(6):
            status, _body = request(server.port, "GET", "/aruco?id=29&token=wrong", source="127.0.0.2")
        assert status == 429  # the guesser is locked out, even with the right token now
        assert request(server.port, "GET", f"/aruco?id=29&token={token}", source="127.0.0.2")[0] == 429
        assert request(server.port, "GET", f"/aruco?id=29&token={token}", source="127.0.0.3")[0] == 200
        assert request(server.port, "GET", "/aruco?id=29", source="127.0.0.4",
                       headers={"Authorization": f"Bearer {token}"})[0] == 200


def test_a_patient_session_on_aruco_is_refused_without_counting_as_a_guess(tmp_path: Path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    token = accounts.new_camera_token()
    with RealServer(create_app(WardService(), accounts)) as server:
        patient = {"room": "F-024", "pin": "0024"}
        status, body = request(server.port, "POST", "/auth?role=patient", form=patient, source="127.0.0.5")
        assert status == 200
        session = json.loads(body)["token"]
        for _ in range(8):
            status, body = request(server.port, "GET", "/aruco?id=29", source="127.0.0.5",
                                   headers={"Authorization": f"Bearer {session}"})
            assert status == 401, body
        assert request(server.port, "GET", f"/aruco?id=29&token={token}", source="127.0.0.5")[0] == 200
