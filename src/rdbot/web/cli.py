"""`rdbot users`: list and change staff accounts, patient PINs and the camera token."""

from __future__ import annotations

import argparse
import getpass
import sys
from collections.abc import Callable
from pathlib import Path

from rdbot.cli import CliError
from rdbot.web.accounts import AccountError, Accounts, default_data_dir, open_accounts

_RESTART = "a running dashboard uses the new value after it restarts"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `rdbot users list|set|remove|set-pin|camera-token`."""
    users = subparsers.add_parser(
        "users", help="staff accounts, patient PINs and the camera token",
        description="Change the dashboard's accounts (stored hashed in DATA/accounts.json). "
        f"Passwords and PINs are asked for without echo. Note: {_RESTART}.",
    )
    users.add_argument("--data", type=Path, default=None, metavar="DIR",
                       help=f"the data folder (default: {default_data_dir()}, the one `rdbot sim` and"
                       " `rdbot brain` use too)")
    actions = users.add_subparsers(title="actions", metavar="ACTION", required=True)
    listing = actions.add_parser("list", help="staff users, rooms, and which demonstration defaults remain")
    listing.set_defaults(run=_list)
    setting = actions.add_parser("set", help="create a staff user or change their password")
    setting.add_argument("user")
    setting.add_argument("--password-stdin", action="store_true", help="read the password from stdin")
    setting.set_defaults(run=_set)
    removing = actions.add_parser("remove", help="delete a staff user")
    removing.add_argument("user")
    removing.set_defaults(run=_remove)
    pin = actions.add_parser("set-pin", help="change a room's patient PIN (4 to 8 digits)")
    pin.add_argument("room")
    pin.add_argument("--pin-stdin", action="store_true", help="read the PIN from stdin")
    pin.set_defaults(run=_set_pin)
    camera = actions.add_parser("camera-token", help="draw a new token for the phone camera (GET /aruco)")
    camera.set_defaults(run=_camera_token)


def _open(args: argparse.Namespace) -> Accounts:
    try:
        return open_accounts(args.data or default_data_dir())
    except (AccountError, OSError) as exc:
        raise CliError(str(exc)) from exc


def _secret(what: str, from_stdin: bool) -> str:
    if from_stdin:
        value = sys.stdin.readline().rstrip("\r\n")
        if not value:
            raise CliError(f"no {what} on standard input")
        return value
    first = getpass.getpass(f"New {what}: ")
    if getpass.getpass(f"New {what} again: ") != first:
        raise CliError(f"the two {what}s differ; nothing changed")
    return first


def _save(accounts: Accounts, done: str) -> int:
    try:
        accounts.save()
    except OSError as exc:
        raise CliError(f"cannot write {accounts.path}: {exc}") from exc
    print(f"{done} in {accounts.path}; {_RESTART}")
    return 0


def _list(args: argparse.Namespace) -> int:
    accounts = _open(args)
    defaults = set(accounts.defaults_in_force())
    print(f"accounts file: {accounts.path}")
    for name in accounts.staff_names():
        flag = "  (demonstration default password)" if f"staff {name}" in defaults else ""
        print(f"staff  {name}{flag}")
    rooms = accounts.rooms
    print(f"rooms  {len(rooms)}: {', '.join(rooms) if rooms else 'none yet (start the robot once)'}")
    for note in sorted(d for d in defaults if d.startswith("PIN")):
        print(f"warning: {note} still follow the demonstration rule (last 4 digits of the room)")
    print(f"camera token: {'set' if accounts.has_camera_token() else 'none (only staff may call /aruco)'}")
    return 0


def _set(args: argparse.Namespace) -> int:
    def change(accounts: Accounts) -> None:
        accounts.set_staff(args.user, _secret("password", args.password_stdin))

    return _change(args, change, f"password of {args.user} set")


def _remove(args: argparse.Namespace) -> int:
    return _change(args, lambda accounts: accounts.remove_staff(args.user), f"{args.user} removed")


def _set_pin(args: argparse.Namespace) -> int:
    def change(accounts: Accounts) -> None:
        accounts.set_pin(args.room, _secret("PIN", args.pin_stdin))

    return _change(args, change, f"PIN of room {args.room} set")


def _change(args: argparse.Namespace, change: Callable[[Accounts], None], done: str) -> int:
    """Open the accounts, make one change (a refused one is a one-line error), save, say what was done."""
    accounts = _open(args)
    try:
        change(accounts)
    except AccountError as exc:
        raise CliError(str(exc)) from exc
    return _save(accounts, done)


def _camera_token(args: argparse.Namespace) -> int:
    accounts = _open(args)
    token = accounts.new_camera_token()
    _save(accounts, "new camera token stored (hashed)")
    print(f"camera token (shown once; the phone sends it as ?token=... or a Bearer header): {token}")
    return 0
