"""The `rdbot` command: one sub-command (or a few of one kind) per module of this package.

This package is the top layer: it may import every other one, and nothing imports it but
`rdbot.__main__` and the console script. Each command here is argparse and a thin function over a
core; a core's own error (a ValueError of its kind) becomes a `CliError` here, printed as one line.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rdbot import __version__
from rdbot.cli import base_sim, camera, certs, maps, realtime, replay, scenario, sim, store, users, wire
from rdbot.cli.errors import CliError

__all__ = ["CliError", "build_parser", "main"]

# Each module here has `register(subparsers)`, which adds its sub-command(s) and sets
# `run=callable(args) -> int` as the parser default. Keep this list in the order of `--help`.
COMMAND_MODULES = (wire, maps, users, base_sim, sim, scenario, realtime, store, replay, camera, certs)


def build_parser() -> argparse.ArgumentParser:
    """The whole command-line grammar, sub-commands included."""
    parser = argparse.ArgumentParser(
        prog="rdbot",
        description="R.D: an autonomous hospital delivery robot - brain, base, wire and simulator.",
    )
    parser.add_argument("--version", action="version", version=f"rdbot {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the process exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):  # no command: say what there is, and fail like any usage error
        parser.print_help(sys.stderr)
        print("\nrdbot: error: give a command, for example `rdbot sim`", file=sys.stderr)
        return 2
    try:
        return int(args.run(args) or 0)
    except CliError as exc:
        print(f"rdbot: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
