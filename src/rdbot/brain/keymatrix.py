"""The 4×4 matrix keypad's logic, sans-I/O: which keys a scan sees closed and when, in; key presses out.

    keys = KeyMatrix()
    keys.update(now, frozenset({"5"}))     # -> []     (not yet stable)
    keys.update(now + 0.03, frozenset({"5"}))  # -> ["5"]  (pressed, debounced: one event per press)

- A key counts as pressed (or released) once every scan for `debounce_s` has seen it so: contact
  bounce shorter than that is not a press.
- A press types its key once; a key held down, or stuck, types nothing more until it is released.
- Two keys down together each type once (in the order they settled, layout order within one scan).
- Three or more keys down at once is not trusted: without diodes, a matrix then shows phantom keys
  (two keys of a row and one of the same column close a fourth circuit), so no new key is typed
  until fewer than three are down.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

LAYOUT: tuple[str, ...] = ("123A", "456B", "789C", "*0#D")  # the seed's keypad, row by row
DEBOUNCE_S = 0.02
MAX_KEYS = 2


def key_at(row: int, col: int) -> str:
    """The key at a row and column of the layout."""
    return LAYOUT[row][col]


@dataclass(slots=True)
class _Key:
    down: bool = False  # the debounced state
    since: float = 0.0  # when the raw state last changed
    raw: bool = False


class KeyMatrix:
    """Debounces scans of the matrix and turns them into one key event per press."""

    def __init__(self, debounce_s: float = DEBOUNCE_S) -> None:
        if not debounce_s >= 0:
            raise ValueError(f"debounce_s must be 0 or more seconds, got {debounce_s!r}")
        self._debounce_s = debounce_s
        self._keys = {key: _Key() for row in LAYOUT for key in row}
        self._order = [key for row in LAYOUT for key in row]

    def update(self, now: float, closed: Iterable[str]) -> list[str]:
        """One scan at `now` seeing `closed` keys closed; returns the keys typed by it, in order."""
        closed = frozenset(closed)
        unknown = closed - self._keys.keys()
        if unknown:
            raise ValueError(f"keypad scan: no key {sorted(unknown)[0]!r} on a {'/'.join(LAYOUT)} keypad")
        settled: list[str] = []
        for key in self._order:
            state = self._keys[key]
            raw = key in closed
            if raw != state.raw:
                state.raw, state.since = raw, now
            if raw != state.down and now - state.since >= self._debounce_s:
                state.down = raw
                if raw:
                    settled.append(key)
        if sum(state.down for state in self._keys.values()) > MAX_KEYS:
            return []
        return settled

    @property
    def down(self) -> frozenset[str]:
        """The keys held down now (debounced)."""
        return frozenset(key for key, state in self._keys.items() if state.down)
