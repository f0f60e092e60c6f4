"""Typed reads of TOML tables that collect every problem of a file instead of stopping at the first."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any


class SiteError(ValueError):
    """A site (or its geometry) is refused: `problems` holds one message per problem, each naming the key."""

    def __init__(self, problems: Sequence[str]) -> None:
        self.problems = tuple(problems)
        super().__init__("\n".join(self.problems))


_MISSING: Any = object()


class Problems:
    """The problems found in one file; each message starts with the file's name and the key."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.messages: list[str] = []

    def add(self, where: str, message: str) -> None:
        """Record `message` about the key `where` ("" for the file as a whole)."""
        self.messages.append(f"{self.source}: {where}: {message}" if where else f"{self.source}: {message}")

    def raise_if_any(self) -> None:
        """Raise SiteError carrying every problem recorded, if there is one."""
        if self.messages:
            raise SiteError(self.messages)

    def _get(self, table: Mapping[str, Any], key: str, where: str, default: Any) -> tuple[Any, bool]:
        """(value, True) if `key` is there, else (default, False), reporting it if it was required."""
        if key in table:
            return table[key], True
        if default is _MISSING:
            self.add(_join(where, key), "missing")
            return None, False
        return default, False

    def number(
        self, table: Mapping[str, Any], key: str, where: str = "", default: Any = _MISSING,
        positive: bool = False,
    ) -> float | None:
        """A finite number (int or float), > 0 if `positive`; None after recording a problem."""
        value, present = self._get(table, key, where, default)
        if not present:
            return value
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.add(_join(where, key), f"expected a number, got {value!r}")
            return None
        if positive and value <= 0:
            self.add(_join(where, key), f"expected a number above 0, got {value!r}")
            return None
        return float(value)

    def integer(
        self, table: Mapping[str, Any], key: str, where: str = "", default: Any = _MISSING,
        low: int | None = None, high: int | None = None,
    ) -> int | None:
        """An integer within [low, high]; None after recording a problem."""
        value, present = self._get(table, key, where, default)
        if not present:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            self.add(_join(where, key), f"expected a whole number, got {value!r}")
            return None
        if (low is not None and value < low) or (high is not None and value > high):
            self.add(_join(where, key), f"expected a whole number from {low} to {high}, got {value}")
            return None
        return value

    def text(
        self, table: Mapping[str, Any], key: str, where: str = "", default: Any = _MISSING
    ) -> str | None:
        """A non-empty string; None after recording a problem."""
        value, present = self._get(table, key, where, default)
        if not present:
            return value
        if not isinstance(value, str) or not value.strip():
            self.add(_join(where, key), f"expected a non-empty string, got {value!r}")
            return None
        return value

    def numbers(
        self, table: Mapping[str, Any], key: str, where: str, count: int, default: Any = _MISSING
    ) -> tuple[float, ...] | None:
        """A list of exactly `count` finite numbers, as a tuple of floats; None after recording a problem."""
        value, present = self._get(table, key, where, default)
        if not present:
            return value
        good = isinstance(value, list) and len(value) == count and all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value
        )
        if not good:
            self.add(_join(where, key), f"expected a list of {count} numbers, got {value!r}")
            return None
        return tuple(float(v) for v in value)

    def tables(self, table: Mapping[str, Any], key: str) -> list[Mapping[str, Any]]:
        """The array of tables `[[key]]` (empty if absent); entries that are not tables are reported."""
        value = table.get(key, [])
        if not isinstance(value, list):
            self.add(key, f"expected an array of tables ([[{key}]]), got {type(value).__name__}")
            return []
        good = []
        for i, entry in enumerate(value):
            if isinstance(entry, dict):
                good.append(entry)
            else:
                self.add(f"{key}[{i}]", f"expected a table, got {entry!r}")
        return good

    def only(self, table: Mapping[str, Any], allowed: Iterable[str], where: str = "") -> None:
        """Report every key of `table` not in `allowed` (a typo is caught, not silently ignored)."""
        allowed = tuple(allowed)
        for key in table:
            if key not in allowed:
                self.add(_join(where, key), f"unknown key; expected one of: {', '.join(allowed)}")


def _join(where: str, key: str) -> str:
    return f"{where}: {key}" if where else key


def read_toml(path: Path, problems: Problems) -> tuple[bytes, dict[str, Any]] | None:
    """The bytes of the TOML file at `path` and the document they hold, or None after recording why not."""
    try:
        data = path.read_bytes()
        return data, tomllib.loads(data.decode("utf-8"))
    except FileNotFoundError:
        problems.add("", f"file not found: {path}")
    except (OSError, UnicodeDecodeError) as exc:
        problems.add("", f"cannot read {path}: {exc}")
    except tomllib.TOMLDecodeError as exc:
        problems.add("", f"not valid TOML: {exc}")
    return None
