"""Room names however typed ("f024", " F-024 "): the site's spelling, shared by the web log-in and the CLI."""

from __future__ import annotations

from collections.abc import Iterable


def _key(name: str) -> str:
    return "".join(ch for ch in name.casefold() if ch.isalnum())


def room_spelling(rooms: Iterable[str], typed: str) -> str:
    """The room as the site spells it, matching case, spaces and dashes loosely; else `typed` as given."""
    found = [room for room in rooms if _key(room) == _key(typed)]
    return found[0] if len(found) == 1 else typed
