"""Staff accounts and patient PINs, hashed with scrypt in a JSON file of the data folder.

The demonstration site's defaults (SPEC §5: admin/robot2024, infirmier/soins123; a patient's PIN
is the last 4 digits of the room, "F-024" -> "0024") are written hashed when the file is first
created and flagged as defaults until `rdbot users` changes them. Nothing here is ever sent to a
browser.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import re
import secrets
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ACCOUNTS_FILE = "accounts.json"
DEMO_STAFF: Mapping[str, str] = {"admin": "robot2024", "infirmier": "soins123"}
MIN_PASSWORD_LENGTH = 8
_FORMAT = 1
_USER_RE = re.compile(r"[A-Za-z0-9._-]{1,32}")
_PIN_RE = re.compile(r"[0-9]{4,8}")


class DataFolderError(ValueError):
    """A data folder that cannot be used; the message names the folder and says what to do."""


class AccountError(ValueError):
    """A bad user name, password, PIN, room or accounts file; the message says what to do."""


@dataclass(frozen=True, slots=True)
class ScryptParams:
    """scrypt cost: n (CPU/memory, a power of 2), r (block size), p (parallelism).

    The default costs about 32 MiB and 0.1 s per check on the robot's class of machine.
    """

    n: int = 2**15
    r: int = 8
    p: int = 1


def default_pin(room: str) -> str:
    """The demonstration PIN rule: the last 4 digits of the room, zero-padded ("F-024" -> "0024")."""
    digits = "".join(ch for ch in room if ch.isdigit())
    if not digits:
        raise AccountError(f"room {room!r}: the default PIN rule needs digits in the room name; set a PIN")
    return digits[-4:].zfill(4)


def _hash(secret: str, params: ScryptParams) -> dict[str, Any]:
    salt = secrets.token_bytes(16)
    digest = _scrypt(secret, salt, params)
    return {"salt": salt.hex(), "hash": digest.hex(), "n": params.n, "r": params.r, "p": params.p}


def _scrypt(secret: str, salt: bytes, params: ScryptParams) -> bytes:
    maxmem = 128 * params.r * params.n * 2 + 2**20
    return hashlib.scrypt(
        secret.encode(), salt=salt, n=params.n, r=params.r, p=params.p, maxmem=maxmem, dklen=32
    )


def _unmatchable(params: ScryptParams) -> dict[str, Any]:
    """A record no secret matches, checked at the cost of a real one (for unknown users and rooms).

    Random bytes stand for its hash: nothing needs to be hashed to make it (an open costs no scrypt).
    """
    return {"salt": secrets.token_hex(16), "hash": secrets.token_hex(32),
            "n": params.n, "r": params.r, "p": params.p}


def _matches(secret: str, record: Mapping[str, Any]) -> bool:
    params = ScryptParams(int(record["n"]), int(record["r"]), int(record["p"]))
    digest = _scrypt(secret, bytes.fromhex(record["salt"]), params)
    return hmac.compare_digest(digest, bytes.fromhex(record["hash"]))


class Accounts:
    """Staff passwords, patient PINs and the camera token, each stored as a salted scrypt hash.

    Build one with `open_accounts`; after changing it, `save()` writes the file back.
    """

    def __init__(self, path: Path, data: Mapping[str, Any], rooms: Iterable[str], params: ScryptParams):
        """Prefer `open_accounts`; `data` is the parsed file, `rooms` the site's patient rooms."""
        self._path = path
        self._params = params
        self._staff: dict[str, dict[str, Any]] = {k: dict(v) for k, v in data.get("staff", {}).items()}
        self._pins: dict[str, dict[str, Any]] = {k: dict(v) for k, v in data.get("pins", {}).items()}
        self._camera: dict[str, Any] | None = data.get("camera")
        self._rooms = tuple(rooms)
        self._dummy = _unmatchable(params)
        self._changed = not path.exists()
        for room in self._rooms:
            if room not in self._pins:
                self._pins[room] = {**_hash(default_pin(room), params), "default": True}
                self._changed = True

    @property
    def path(self) -> Path:
        """The JSON file these accounts live in."""
        return self._path

    @property
    def rooms(self) -> tuple[str, ...]:
        """The rooms a patient may log in for (the site's rooms)."""
        return self._rooms

    def staff_names(self) -> list[str]:
        """The staff user names, sorted."""
        return sorted(self._staff)

    def default_staff(self) -> list[str]:
        """The staff users whose password is still the demonstration default, sorted."""
        return [name for name, record in sorted(self._staff.items()) if record.get("default")]

    def default_pin_rooms(self) -> list[str]:
        """The rooms whose PIN still follows the demonstration rule, in the site's order."""
        return [room for room in self._rooms if self._pins[room].get("default")]

    def defaults_in_force(self) -> list[str]:
        """What still uses the demonstration defaults, e.g. ["staff admin", "PIN of 19 rooms"]."""
        found = [f"staff {name}" for name in self.default_staff()]
        rooms = self.default_pin_rooms()
        if rooms:
            found.append(f"PIN of {len(rooms)} room{'s' if len(rooms) > 1 else ''}")
        return found

    def verify_staff(self, user: str, password: str) -> bool:
        """Whether `password` is `user`'s; costs the same time for unknown users."""
        record = self._staff.get(user)
        ok = _matches(password, record or self._dummy)
        return ok and record is not None

    def verify_patient(self, room: str, pin: str) -> bool:
        """Whether `pin` opens `room`'s patient view; costs the same time for unknown rooms."""
        record = self._pins.get(room) if room in self._rooms else None
        ok = _matches(pin, record or self._dummy)
        return ok and record is not None

    def verify_camera(self, token: str) -> bool:
        """Whether `token` is the camera's (the phone that calls GET /aruco); False when none is set.

        The token is 192 random bits, so a plain SHA-256 keeps it safe and checks it in microseconds
        (a camera may call several times a second); passwords and PINs need the slow KDF, it does not.
        """
        if self._camera is None:
            return False
        digest = hashlib.sha256(token.encode()).digest()
        return hmac.compare_digest(digest, bytes.fromhex(self._camera["sha256"]))

    def has_camera_token(self) -> bool:
        """Whether a camera token has been drawn (`rdbot users camera-token`)."""
        return self._camera is not None

    def set_staff(self, user: str, password: str) -> None:
        """Create `user` or change their password (at least MIN_PASSWORD_LENGTH characters)."""
        if not _USER_RE.fullmatch(user):
            raise AccountError(f"user name {user!r}: use 1-32 letters, digits, '.', '_' or '-'")
        if len(password) < MIN_PASSWORD_LENGTH:
            raise AccountError(f"password for {user}: use at least {MIN_PASSWORD_LENGTH} characters")
        self._staff[user] = {**_hash(password, self._params), "default": DEMO_STAFF.get(user) == password}
        self._changed = True

    def remove_staff(self, user: str) -> None:
        """Delete `user`; the last staff account cannot be removed (nobody could order)."""
        if user not in self._staff:
            raise AccountError(f"no staff user {user!r}; `rdbot users list` shows them")
        if len(self._staff) == 1:
            raise AccountError(f"{user} is the last staff account: add another before removing it")
        del self._staff[user]
        self._changed = True

    def set_pin(self, room: str, pin: str) -> None:
        """Change `room`'s patient PIN (4 to 8 digits)."""
        if room not in self._rooms:
            raise AccountError(f"unknown room {room!r}; the site's rooms are {', '.join(self._rooms)}")
        if not _PIN_RE.fullmatch(pin):
            raise AccountError(f"PIN for {room}: use 4 to 8 digits")
        self._pins[room] = {**_hash(pin, self._params), "default": pin == default_pin(room)}
        self._changed = True

    def new_camera_token(self) -> str:
        """Draw a new camera token (replacing any old one) and return it; only its hash is kept.

        Hex digits only: a token is typed after `--camera-token` and put in URLs, so it never starts
        with "-" (which a command line would read as an option) and needs no quoting.
        """
        token = secrets.token_hex(24)
        self._camera = {"sha256": hashlib.sha256(token.encode()).hexdigest()}
        self._changed = True
        return token

    def save(self) -> None:
        """Write the file back if anything changed (atomically, readable by its owner only)."""
        if not self._changed:
            return
        data = {"format": _FORMAT, "staff": self._staff, "pins": self._pins, "camera": self._camera}
        self._path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self._path.with_name(self._path.name + ".tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            json.dump(data, out, indent=1, sort_keys=True)
        os.replace(tmp, self._path)
        self._changed = False


def open_accounts(
    data_dir: Path, rooms: Iterable[str] | None = None, params: ScryptParams | None = None
) -> Accounts:
    """The accounts of `data_dir`, created with the demonstration defaults (hashed) if absent.

    `rooms` are the site's patient rooms (each without a PIN gets the default rule's, hashed);
    None takes the rooms the file already knows (for `rdbot users`, which has no site at hand).
    """
    params = params or ScryptParams()
    path = Path(data_dir) / ACCOUNTS_FILE
    if path.exists():
        data = _read(path)
    else:
        data = {"staff": {user: {**_hash(pw, params), "default": True} for user, pw in DEMO_STAFF.items()}}
    if rooms is None:
        rooms = sorted(data.get("pins", {}))
    accounts = Accounts(path, data, rooms, params)
    accounts.save()
    return accounts


def _read(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        msg = f"{path}: unreadable accounts file ({exc}); fix it or delete it for the defaults"
        raise AccountError(msg) from exc
    if not isinstance(data, dict) or data.get("format") != _FORMAT:
        raise AccountError(f"{path}: not an R.D accounts file (format {_FORMAT}); fix it or delete it")
    for section in ("staff", "pins"):
        records = data.get(section, {})
        if not isinstance(records, dict) or not all(_valid_record(r) for r in records.values()):
            raise AccountError(f"{path}: section {section!r} is damaged; fix it or delete the file")
    if data.get("camera") is not None and not _valid_camera(data["camera"]):
        raise AccountError(f"{path}: the camera token record is damaged; set a new one with `rdbot users`")
    return data


def _valid_record(record: Any) -> bool:
    if not isinstance(record, dict):
        return False
    try:
        bytes.fromhex(record["salt"])
        bytes.fromhex(record["hash"])
        return all(isinstance(record[k], int) and record[k] > 0 for k in ("n", "r", "p"))
    except (KeyError, TypeError, ValueError):
        return False


def _valid_camera(record: Any) -> bool:
    try:
        return len(bytes.fromhex(record["sha256"])) == 32
    except (KeyError, TypeError, ValueError):
        return False


def default_data_dir() -> Path:
    """The per-user data folder: $XDG_DATA_HOME/rdbot, else ~/.local/share/rdbot."""
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "rdbot"


def data_folder(path: Path | None) -> Path:
    """The data folder `path` (the default one if None), created if missing; DataFolderError if it
    is a file, cannot be created or is not writable."""
    folder = path if path is not None else default_data_dir()
    if folder.exists() and not folder.is_dir():
        raise DataFolderError(f"{folder} is a file, not a folder: give a folder (it is created if missing)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DataFolderError(f"{folder}: cannot create the folder: {exc.strerror or exc}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise DataFolderError(f"{folder}: the folder is not writable by you: give another one")
    return folder
