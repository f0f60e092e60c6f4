"""`rdbot users`: list and change staff accounts, patient PINs and the camera token."""

from __future__ import annotations

import argparse
import getpass
import sys
from collections.abc import Callable
from pathlib import Path

from rdbot.cli.errors import CliError
from rdbot.web.accounts import AccountError, Accounts, default_data_dir, open_accounts

_RESTART = "a running dashboard uses the new value after it restarts"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `rdbot users list|set|remove|set-pin|camera-token`."""
    users = subparsers.add_parser(
        "users", help="staff accounts, patient PINs and the camera token",
        description="Change the dashboard's accounts (stored hashed in DATA/accounts.json). "
        f"Passwords and PINs are asked for without echo. Note: {_RESTART}.",
    )
    _add_common(users)
    users.set_defaults(data=None, site=None)
    actions = users.add_subparsers(title="actions", metavar="ACTION", required=True)
    _action(actions, "list", "list the staff users, the rooms and which demonstration defaults remain", _list)
    setting = _action(actions, "set", "create a staff user or change their password", _set)
    setting.add_argument("user", metavar="USER", help="the staff user name, e.g. infirmier")
    setting.add_argument("--password-stdin", action="store_true", help="read the password from stdin")
    removing = _action(actions, "remove", "delete a staff user", _remove)
    removing.add_argument("user", metavar="USER", help="the staff user name")
    pin = _action(actions, "set-pin", "change a room's patient PIN (4 to 8 digits)", _set_pin)
    pin.add_argument("room", metavar="ROOM", help="the room as the site names it (any case), e.g. F-024")
    pin.add_argument("--pin-stdin", action="store_true", help="read the PIN from stdin")
    _action(actions, "camera-token", "draw a new token for the phone camera (GET /aruco)", _camera_token)


def _action(
    actions: argparse._SubParsersAction, name: str, about: str, run: Callable[[argparse.Namespace], int]
) -> argparse.ArgumentParser:
    parser = actions.add_parser(name, help=about, description=about[0].upper() + about[1:] + ".")
    _add_common(parser)
    parser.set_defaults(run=run)
    return parser


def _add_common(parser: argparse.ArgumentParser) -> None:
    """--data and --site, accepted before or after the action (SUPPRESS: an absent one keeps the other's)."""
    parser.add_argument("--data", type=Path, default=argparse.SUPPRESS, metavar="DIR",
                        help=f"the data folder (default: {default_data_dir()}, the one `rdbot sim` and"
                        " `rdbot brain` use too)")
    parser.add_argument("--site", default=argparse.SUPPRESS, metavar="SITE",
                        help="take the patient rooms from this site file or shipped site (floor-f);"
                        " default: the rooms the accounts file already knows")


def _open(args: argparse.Namespace) -> Accounts:
    from rdbot.cli.options import data_folder, site_arg

    rooms = site_arg(args.site).rooms if args.site is not None else None
    folder = data_folder(args.data)
    try:
        return open_accounts(folder, rooms)
    except (AccountError, OSError) as exc:
        raise CliError(str(exc)) from None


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
    known = ", ".join(rooms) if rooms else "none yet (give --site, or run `rdbot sim` or `rdbot brain` here)"
    print(f"rooms  {len(rooms)}: {known}")
    for note in sorted(d for d in defaults if d.startswith("PIN")):
        print(f"warning: {note} still follow the demonstration rule (last 4 digits of the room)")
    print(f"camera token: {'set' if accounts.has_camera_token() else 'none (only staff may call /aruco)'}")
    return 0


def _set(args: argparse.Namespace) -> int:
    def change(accounts: Accounts) -> None:
        accounts.set_staff(args.user, _secret("password", args.password_stdin))

    return _change(_open(args), change, f"password of {args.user} set")


def _remove(args: argparse.Namespace) -> int:
    return _change(_open(args), lambda accounts: accounts.remove_staff(args.user), f"{args.user} removed")


def _set_pin(args: argparse.Namespace) -> int:
    from rdbot.sites.spelling import room_spelling  # rdbot.sites loads numpy: not for `--help`

    accounts = _open(args)
    if not accounts.rooms:
        raise CliError(f"no rooms are known yet in {accounts.path}: give the site with --site (e.g. --site "
                       "floor-f), or run `rdbot sim` or `rdbot brain` once with this data folder")
    room = room_spelling(accounts.rooms, args.room)

    def change(accounts: Accounts) -> None:
        accounts.set_pin(room, _secret("PIN", args.pin_stdin))

    return _change(accounts, change, f"PIN of room {room} set")


def _change(accounts: Accounts, change: Callable[[Accounts], None], done: str) -> int:
    """Make one change to the accounts (a refused one is a one-line error), save, say what was done."""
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
