"""`rdbot sim` as a newcomer meets it: one data folder with `rdbot users`, a banner that tells the truth."""

import json
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

from conftest import FAST_KDF, ROOMS
from rdbot.run.simserve import SIM_STORE, banner
from rdbot.web.accounts import open_accounts

NEW_PASSWORD = "ward-3-tablet"


def _rdbot(*args: str, env: dict[str, str], stdin: str = "") -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rdbot", *args], input=stdin, capture_output=True,
                          text=True, env=env, check=True)


def _log_in(url: str, user: str, password: str) -> int:
    form = urllib.parse.urlencode({"user": user, "pass": password}).encode()
    try:
        with urllib.request.urlopen(urllib.request.Request(f"{url}auth?role=staff", data=form)) as answer:
            return answer.status
    except urllib.error.HTTPError as error:
        return error.code


def _banner_of(process: subprocess.Popen[str]) -> str:
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stdout], daemon=True).start()
    seen: list[str] = []
    while not seen or "stop with Ctrl+C" not in seen[-1]:
        seen.append(lines.get(timeout=180))  # a hang guard, not a timing check
    return "".join(seen)


def test_a_password_set_with_rdbot_users_is_the_one_rdbot_sim_asks_for(tmp_path: Path):
    env = {**os.environ, "XDG_DATA_HOME": str(tmp_path)}
    _rdbot("users", "set", "admin", "--password-stdin", env=env, stdin=NEW_PASSWORD + "\n")
    process = subprocess.Popen([sys.executable, "-m", "rdbot", "sim", "--port", "0", "--people", "0"],
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
    try:
        shown = _banner_of(process)
        url = re.search(r"dashboard: (http://127\.0\.0\.1:(\d+)/)", shown)
        assert url and url.group(2) != "0", shown
        assert "admin / robot2024" not in shown and "infirmier / soins123" in shown
        assert str(tmp_path / "rdbot" / "accounts.json") in shown
        assert _log_in(url.group(1), "admin", NEW_PASSWORD) == 200
        assert _log_in(url.group(1), "admin", "robot2024") == 401
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=60)
    data = tmp_path / "rdbot"
    assert (data / SIM_STORE).is_file()
    assert not (data / "rdbot.sqlite").exists() and not (data / "sim").exists()  # the robot's store untouched
    listed = _rdbot("users", "list", env=env).stdout
    assert "F-024" in listed  # the rooms `rdbot sim` brought are those `rdbot users set-pin` knows


def test_the_banner_names_a_url_to_open_and_only_the_defaults_still_in_force(tmp_path: Path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    fresh = banner("ward", "0.0.0.0", 8080, accounts, 2.0)
    assert "dashboard: http://127.0.0.1:8080/" in fresh and "network addresses" in fresh
    assert "admin / robot2024" in fresh and "room F-024 with PIN 0024" in fresh
    assert "http://[::1]:9000/" in banner("ward", "::1", 9000, accounts, 1.0)
    assert "demo:" not in fresh and "to F-032, F-024: log in as staff" in banner(
        "ward", "127.0.0.1", 8080, accounts, 1.0, ("F-032", "F-024"))

    accounts.set_staff("admin", NEW_PASSWORD)
    accounts.set_staff("infirmier", NEW_PASSWORD)
    for room in ROOMS:
        accounts.set_pin(room, "123456")
    changed = banner("ward", "127.0.0.1", 8080, accounts, 1.0)
    assert "robot2024" not in changed and "soins123" not in changed and "PIN" not in changed
    assert f"accounts:  {accounts.path} (set with `rdbot users`)" in changed
    assert json.loads(accounts.path.read_text())  # the file the banner names is the accounts file
