"""Mission commands sent more than once, as the base sends its events: a lost packet loses nothing.

Commands carry no checksum and get no acknowledgement, so a hatch, unlock or LCD command lost on
the line would leave a patient before a locked hatch. Each is sent again at the next navigation
steps, and only the latest of its group is: a newer LCD message or hatch command replaces the
older one's repeats, so the base never goes back to a stale state; the LCD's repeat goes out
last, so a repeated UNLOCK (which shows its own prompt) never hides the latest text. Motion is
not repeated here: the pilot commands motion at every step anyway.
"""

from __future__ import annotations

from rdbot.protocol import Action, Command

_GROUPS = {
    Action.UNLOCK: "unlock",  # delivery mode (its LCD prompt comes as an LCD message after it)
    Action.OPEN_SERVO: "hatch",
    Action.CLOSE_SERVO: "hatch",
    Action.LCD_MSG: "lcd",
}
_ORDER = ("unlock", "hatch", "lcd")  # repeats go out in this order: the LCD's latest text stays shown


class Repeater:
    """Holds the repeats still due, one command per group."""

    def __init__(self, times: int) -> None:
        self._extra = times - 1
        self._pending: dict[str, tuple[Command, int]] = {}  # group -> (command, repeats left)

    def sent(self, command: Command) -> None:
        """`command` went out once: schedule its repeats, replacing older ones of its group."""
        group = _GROUPS.get(command.action)
        if group is not None and self._extra > 0:
            self._pending[group] = (command, self._extra)

    def cancel(self, *actions: Action) -> None:
        """Drop pending repeats of these actions (the base already did what they ask, or undid it)."""
        self._pending = {g: (c, n) for g, (c, n) in self._pending.items() if c.action not in actions}

    def due(self) -> list[Command]:
        """One repeat of each pending command, for this step."""
        out = [self._pending[g][0] for g in _ORDER if g in self._pending]
        self._pending = {g: (c, n - 1) for g, (c, n) in self._pending.items() if n > 1}
        return out
