"""The delivery code and the 4×4 keypad: codes drawn by chance, digits, `*` validates, `#` clears, lockout."""

from __future__ import annotations

import enum
import hmac
from dataclasses import dataclass

from rdbot.chance import OS_CHANCE, Chance


def draw_code(digits: int, chance: Chance = OS_CHANCE) -> str:
    """A delivery code of `digits` decimal digits, zero-padded, drawn from `chance` (the OS's by default)."""
    return f"{chance.randbelow(10**digits):0{digits}d}"


class Press(enum.Enum):
    """What one key press did."""

    IGNORED = "ignored"  # A-D, a seventh digit, `*` with nothing typed
    TYPED = "typed"
    CLEARED = "cleared"
    RIGHT = "right"
    WRONG = "wrong"
    LOCKED = "locked"  # a wrong code that used up the last attempt
    REFUSED = "refused"  # the keypad is locked


@dataclass(frozen=True, slots=True)
class KeyResult:
    """A press's effect: what happened, how many digits are typed now, wrong codes so far."""

    press: Press
    typed: int
    failures: int


class Keypad:
    """Entry of one order's code; counts wrong codes and locks after `attempts` of them in a row."""

    def __init__(self, code: str, attempts: int, lockout_s: float, failures: int = 0) -> None:
        self._code = code
        self._attempts = attempts
        self._lockout_s = lockout_s
        self._entry = ""
        self.failures = failures
        self.locked_until: float | None = None

    @property
    def locked(self) -> bool:
        """Whether key presses are refused."""
        return self.locked_until is not None

    def lock(self, now: float) -> None:
        """Refuse presses until `now + lockout`."""
        self._entry = ""
        self.locked_until = now + self._lockout_s

    def unlock(self) -> None:
        """Accept presses again, with a fresh count of attempts."""
        self.locked_until = None
        self.failures = 0

    def expired(self, now: float) -> bool:
        """Whether a lock is due to end at `now`."""
        return self.locked_until is not None and now >= self.locked_until

    def press(self, key: str, now: float) -> KeyResult:
        """Apply one key already checked by `rdbot.vocab.keypad_key`."""
        if self.locked:
            return self._result(Press.REFUSED)
        if key.isdigit():
            if len(self._entry) >= len(self._code):
                return self._result(Press.IGNORED)
            self._entry += key
            return self._result(Press.TYPED)
        if key == "#":
            self._entry = ""
            return self._result(Press.CLEARED)
        if key != "*" or not self._entry:
            return self._result(Press.IGNORED)
        entry, self._entry = self._entry, ""
        if hmac.compare_digest(entry, self._code):
            return self._result(Press.RIGHT)
        self.failures += 1
        if self.failures >= self._attempts:
            self.lock(now)
            return self._result(Press.LOCKED)
        return self._result(Press.WRONG)

    def _result(self, press: Press) -> KeyResult:
        return KeyResult(press, len(self._entry), self.failures)
