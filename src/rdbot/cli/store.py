"""`rdbot store`: read a store file's orders and audit trail (one JSON line per row, codes never shown)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING

from rdbot.cli.errors import CliError

if TYPE_CHECKING:
    from rdbot.store.sqlite import Store


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `rdbot store orders | audit`."""
    store = subparsers.add_parser(
        "store", help="read the orders and the audit trail of a store file",
        description="Read an R.D store (SQLite): one JSON line per row, oldest first."
        " Codes are never printed.",
    )
    commands = store.add_subparsers(title="store commands", metavar="STORE_COMMAND", required=True)

    orders = commands.add_parser(
        "orders", help="every order with its lifecycle and times",
        description="Print every order of the store, oldest first, one JSON line each: room, status, "
        "who ordered, loaded, opened and closed it, and when (never its code).",
    )
    orders.add_argument("file", metavar="FILE", help="the store file")
    orders.add_argument("--room", metavar="ROOM", help="only this room's orders, e.g. F-024")
    orders.set_defaults(run=_run_orders)

    audit = commands.add_parser(
        "audit", help="the chain-of-custody trail",
        description="Print the chain-of-custody trail, oldest first, one JSON line per event: who did "
        "what to which order, and when.",
    )
    audit.add_argument("file", metavar="FILE", help="the store file")
    audit.add_argument("--order", metavar="ID", help="only this order's rows")
    audit.add_argument("--limit", type=int, default=100, metavar="N",
                       help="the latest N rows (default %(default)s)")
    audit.set_defaults(run=_run_audit)


def _open(file: str) -> Store:
    from rdbot.store.sqlite import Store, StoreError

    path = Path(file)
    if not path.is_file():
        raise CliError(f"no store file at {path}: give the path of an existing store")
    try:
        return Store(path)
    except StoreError as exc:
        raise CliError(str(exc)) from None


def _run_orders(args: argparse.Namespace) -> int:
    with _open(args.file) as store:
        for stored in store.orders(room=args.room):
            row = {**stored.order.summary(), "created_at": stored.created_at, "updated_at": stored.updated_at}
            print(json.dumps(row))
    return 0


def _run_audit(args: argparse.Namespace) -> int:
    if args.limit < 1:
        raise CliError(f"--limit must be at least 1, got {args.limit}")
    with _open(args.file) as store:
        for entry in store.audit(order_id=args.order, limit=args.limit):
            print(json.dumps(dataclasses.asdict(entry)))
    return 0
