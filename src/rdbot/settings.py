"""Frozen configuration dataclasses built from a site's settings table, with clear errors on bad keys."""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


def _describe(kind: Any) -> str:
    if kind is float:
        return "a number"
    if kind is bool:
        return "true or false"
    if typing.get_origin(kind) is tuple:
        return f"a list of {_describe(typing.get_args(kind)[0])}s"
    if kind is int:
        return "an integer"
    return f"a {getattr(kind, '__name__', kind)}"


def _convert(where: str, kind: Any, value: Any) -> Any:
    if dataclasses.is_dataclass(kind):
        return from_settings(kind, value, where)
    if typing.get_origin(kind) is tuple:
        if isinstance(value, list | tuple):
            item = typing.get_args(kind)[0]
            return tuple(_convert(f"{where}[{i}]", item, v) for i, v in enumerate(value))
    elif kind is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif isinstance(value, kind):
        return value
    raise ValueError(f"setting '{where}' must be {_describe(kind)}, got {value!r}: fix it in the site file")


def from_settings(cls: type[T], settings: Mapping[str, Any], table: str) -> T:
    """`cls` with the fields `settings` names overridden; unknown keys and wrong types raise ValueError."""
    if not isinstance(settings, Mapping):
        raise ValueError(f"settings table [{table}] must be a table of key = value, got {settings!r}")
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(settings) - set(known))
    if unknown:
        raise ValueError(
            f"unknown setting '{table}.{unknown[0]}': the [{table}] table accepts {', '.join(known)}"
        )
    values = {}
    for name, value in settings.items():
        values[name] = _convert(f"{table}.{name}", hints[name], value)
    return cls(**values)
