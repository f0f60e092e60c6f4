"""The `rdbot` command: one sub-command per job, each registered by its own module."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from rdbot import __version__

# Each module here has `register(subparsers)`, which adds its sub-command(s) and sets
# `run=callable(args) -> int` as the parser default. Keep this list in the order of `--help`.
COMMAND_MODULES: tuple[str, ...] = (
    "rdbot.protocol.cli",
    "rdbot.nav.cli",
    "rdbot.web.cli",
    "rdbot.sim.command",
    "rdbot.run.cli",
    "rdbot.store.cli",
    "rdbot.record.cli",
    "rdbot.vision.cli",
    "rdbot.web.certs",
)


class CliError(Exception):
    """A user mistake: printed as one line, exit status 2, never a traceback."""


def build_parser() -> argparse.ArgumentParser:
    """The whole command-line grammar, sub-commands included."""
    parser = argparse.ArgumentParser(
        prog="rdbot",
        description="R.D: an autonomous hospital delivery robot - brain, base, wire and simulator.",
    )
    parser.add_argument("--version", action="version", version=f"rdbot {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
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


if __name__ == "__main__":
    raise SystemExit(main())
