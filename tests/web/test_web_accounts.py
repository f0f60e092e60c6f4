"""Accounts: hashed defaults, changing them with `rdbot users`, sessions and the log-in limiter."""

import io
import json
import stat

import pytest

from conftest import FAST_KDF, ROOMS
from rdbot.cli import main
from rdbot.vocab import Actor, Role
from rdbot.web.accounts import AccountError, ScryptParams, default_pin, open_accounts
from rdbot.web.sessions import LoginLimiter, Sessions


@pytest.mark.parametrize(
    ("room", "pin"), [("F-024", "0024"), ("F-134", "0134"), ("B-12345", "2345"), ("7", "0007")]
)
def test_the_default_pin_is_the_last_four_digits_of_the_room(room, pin):
    assert default_pin(room) == pin


def test_a_room_without_digits_has_no_default_pin():
    with pytest.raises(AccountError, match="set a PIN"):
        default_pin("Kitchen")


def _strings(value):
    """Every string in a JSON value, keys included."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield key
            yield from _strings(item)
    elif isinstance(value, list):
        for item in value:
            yield from _strings(item)
    elif isinstance(value, str):
        yield value


def _is_hex(text: str) -> bool:
    return len(text) >= 16 and all(ch in "0123456789abcdef" for ch in text)


def test_defaults_are_stored_hashed_in_a_private_file(tmp_path):
    accounts = open_accounts(tmp_path, ROOMS)  # the real cost, once
    text = (tmp_path / "accounts.json").read_text()
    readable = [v for v in _strings(json.loads(text)) if not _is_hex(v)]  # salts and hashes are hex
    for secret in ("robot2024", "soins123", "0024", "0032"):
        assert not any(secret in value for value in readable)
        assert f'"{secret}"' not in text
    assert stat.S_IMODE((tmp_path / "accounts.json").stat().st_mode) == 0o600
    record = json.loads(text)["staff"]["admin"]
    assert record["n"] == ScryptParams().n and len(bytes.fromhex(record["salt"])) == 16
    assert accounts.verify_staff("admin", "robot2024") and accounts.verify_staff("infirmier", "soins123")
    assert not accounts.verify_staff("admin", "soins123")
    assert accounts.verify_patient("F-024", "0024") and not accounts.verify_patient("F-024", "0032")


def test_every_user_gets_a_different_salt(tmp_path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    accounts.set_staff("nurse", "robot2024")
    staff = json.loads((tmp_path / "accounts.json").read_text())["staff"]
    accounts.save()
    staff = json.loads((tmp_path / "accounts.json").read_text())["staff"]
    assert (
        staff["nurse"]["salt"] != staff["admin"]["salt"] and staff["nurse"]["hash"] != staff["admin"]["hash"]
    )


def test_defaults_in_force_until_changed(tmp_path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    assert accounts.defaults_in_force() == ["staff admin", "staff infirmier", "PIN of 3 rooms"]
    accounts.set_staff("admin", "a much better one")
    accounts.remove_staff("infirmier")
    for room in ROOMS:
        accounts.set_pin(room, "4711")
    accounts.save()
    again = open_accounts(tmp_path, ROOMS, FAST_KDF)
    assert again.defaults_in_force() == []
    assert again.verify_staff("admin", "a much better one") and not again.verify_staff("admin", "robot2024")
    assert not again.verify_staff("infirmier", "soins123")
    assert again.verify_patient("F-032", "4711") and not again.verify_patient("F-032", "0032")


def test_a_new_room_of_the_site_gets_its_default_pin(tmp_path):
    open_accounts(tmp_path, ROOMS, FAST_KDF)
    grown = open_accounts(tmp_path, [*ROOMS, "F-099"], FAST_KDF)
    assert grown.verify_patient("F-099", "0099")


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda a: a.set_staff("bad name", "longenough"), "user name"),
        (lambda a: a.set_staff("nurse", "short"), "at least 8"),
        (lambda a: a.set_pin("F-999", "1234"), "unknown room"),
        (lambda a: a.set_pin("F-024", "12"), "4 to 8 digits"),
        (lambda a: a.set_pin("F-024", "12ab"), "4 to 8 digits"),
        (lambda a: a.remove_staff("ghost"), "no staff user"),
    ],
)
def test_bad_changes_are_refused_with_a_reason(tmp_path, change, needle):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    with pytest.raises(AccountError, match=needle):
        change(accounts)


def test_the_last_staff_account_cannot_be_removed(tmp_path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    accounts.remove_staff("infirmier")
    with pytest.raises(AccountError, match="last staff account"):
        accounts.remove_staff("admin")


@pytest.mark.parametrize(
    "content", ["{broken", '{"format": 9}', '{"format": 1, "staff": {"a": {"salt": "zz"}}}']
)
def test_a_damaged_file_is_refused_with_what_to_do(tmp_path, content):
    (tmp_path / "accounts.json").write_text(content)
    with pytest.raises(AccountError, match="fix it|delete"):
        open_accounts(tmp_path, ROOMS, FAST_KDF)


def test_the_camera_token_is_shown_once_and_checked(tmp_path):
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    assert not accounts.verify_camera("anything")
    token = accounts.new_camera_token()
    accounts.save()
    assert token not in (tmp_path / "accounts.json").read_text()
    again = open_accounts(tmp_path, ROOMS, FAST_KDF)
    assert again.verify_camera(token) and not again.verify_camera(token + "x")


def test_a_camera_token_can_follow_its_option_on_a_command_line(tmp_path):
    # `rdbot base --camera-token TOKEN`: a token starting with "-" would be read as an option
    accounts = open_accounts(tmp_path, ROOMS, FAST_KDF)
    tokens = [accounts.new_camera_token() for _ in range(300)]
    assert not [t for t in tokens if t.startswith("-") or not t.isalnum()]


def test_rdbot_users_changes_passwords_and_pins(tmp_path, monkeypatch, capsys):
    open_accounts(tmp_path, ROOMS, FAST_KDF)
    monkeypatch.setattr("sys.stdin", io.StringIO("a long new password\n"))
    assert main(["users", "--data", str(tmp_path), "set", "admin", "--password-stdin"]) == 0
    monkeypatch.setattr("sys.stdin", io.StringIO("8642\n"))
    assert main(["users", "--data", str(tmp_path), "set-pin", "F-024", "--pin-stdin"]) == 0
    assert main(["users", "--data", str(tmp_path), "remove", "infirmier"]) == 0
    capsys.readouterr()
    assert main(["users", "--data", str(tmp_path), "list"]) == 0
    listing = capsys.readouterr().out
    assert "staff  admin\n" in listing and "infirmier" not in listing.split("rooms")[0]
    accounts = open_accounts(tmp_path, None, FAST_KDF)
    assert accounts.verify_staff("admin", "a long new password") and accounts.verify_patient("F-024", "8642")
    assert accounts.defaults_in_force() == ["PIN of 2 rooms"]


def test_rdbot_users_reports_mistakes_in_one_line(tmp_path, monkeypatch, capsys):
    open_accounts(tmp_path, ROOMS, FAST_KDF)
    monkeypatch.setattr("sys.stdin", io.StringIO("short\n"))
    assert main(["users", "--data", str(tmp_path), "set", "admin", "--password-stdin"]) == 2
    assert "at least 8 characters" in capsys.readouterr().err
    assert main(["users", "--data", str(tmp_path), "set-pin", "F-999", "--pin-stdin"]) == 2


def test_rdbot_users_camera_token_prints_it_once(tmp_path, capsys):
    assert main(["users", "--data", str(tmp_path), "camera-token"]) == 0
    token = capsys.readouterr().out.strip().rsplit(" ", 1)[-1]
    assert open_accounts(tmp_path, None, FAST_KDF).verify_camera(token)


def test_sessions_expire_and_close():
    sessions = Sessions(ttl_s=60)
    actor = Actor(Role.STAFF, "admin")
    first, second = sessions.open(actor, 0.0), sessions.open(actor, 0.0)
    assert first.token != second.token and len(first.token) >= 40
    assert sessions.get(first.token, 59.0).actor == actor
    assert sessions.get(first.token, 60.0) is None
    sessions.close(second.token)
    assert sessions.get(second.token, 1.0) is None


def test_the_limiter_counts_failures_in_a_sliding_window():
    limiter = LoginLimiter(max_failures=5, window_s=300)
    keys = ["client:a", "staff:admin"]
    for t in range(5):
        assert limiter.retry_after(keys, float(t)) is None
        limiter.failed(keys, float(t))
    assert limiter.retry_after(["staff:admin"], 10.0) == pytest.approx(290.0)
    assert limiter.retry_after(["client:b", "staff:other"], 10.0) is None
    limiter.succeeded("staff:admin")
    assert limiter.retry_after(["staff:admin"], 10.0) is None
    assert limiter.retry_after(["client:a"], 10.0) == pytest.approx(290.0)
    assert limiter.retry_after(keys, 300.0) is None  # the first failure left the window


def test_the_limiter_counts_an_attempt_when_reserved_and_takes_it_back_on_release():
    limiter = LoginLimiter(max_failures=2, window_s=300)
    keys = ["client:a", "room:F-024"]
    assert limiter.reserve(keys, 1.0) is None and limiter.reserve(keys, 2.0) is None
    assert limiter.reserve(keys, 3.0) == pytest.approx(298.0)  # refused, and not counted
    limiter.release(keys, 2.0)  # the second was right (or never checked)
    assert limiter.reserve(keys, 4.0) is None
    assert limiter.retry_after(["client:a"], 5.0) == pytest.approx(296.0)
    limiter.release(keys, 1.0)
    limiter.release(keys, 4.0)
    limiter.release(keys, 4.0)  # nothing left to take back: no error
    assert limiter.retry_after(keys, 5.0) is None
