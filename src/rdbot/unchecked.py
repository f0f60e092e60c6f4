"""Frozen values built without their checks, for the hot paths whose inputs are already in range.

A frozen, slotted dataclass validates in `__post_init__` and stores through `object.__setattr__`:
right for values from outside, a cost where our own code has already bounded every field (the
wire decoder, whose bytes bound the fields; the simulator's sensors). `unchecked(cls)` returns a
constructor taking the fields positionally that fills a twin class with the same slots by plain
attribute stores and then makes it a `cls` (the layouts are identical, so `__class__` assignment
is allowed): the result is an ordinary, immutable `cls`, equal to `cls(...)` of the same fields.
Its `__init__` is generated, as `dataclasses` generates one, so it runs as fast as a handwritten one.
"""

from __future__ import annotations

import keyword
from collections.abc import Callable
from dataclasses import fields, is_dataclass
from typing import Any, TypeVar

T = TypeVar("T")


def unchecked(cls: type[T]) -> Callable[..., T]:
    """A constructor of `cls` (a frozen dataclass with slots) from its fields in order, skipping checks."""
    if not is_dataclass(cls) or "__slots__" not in cls.__dict__:
        raise TypeError(f"unchecked() takes a dataclass with slots=True, got {cls!r}")
    names = tuple(f.name for f in fields(cls))
    if any(keyword.iskeyword(name) or not name.isidentifier() for name in names):
        raise TypeError(f"unchecked() needs identifier field names, got {names!r}")
    namespace: dict[str, Any] = {"cls": cls}
    stores = "".join(f"    self.{name} = {name}\n" for name in names)
    exec(f"def __init__(self, {', '.join(names)}):\n{stores}    self.__class__ = cls\n", namespace)  # noqa: S102
    return type(f"_Unchecked{cls.__name__}", (), {"__slots__": names, "__init__": namespace["__init__"]})
