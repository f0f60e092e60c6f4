"""Lazy package exports: a package's names load their module on first use (keeps `rdbot --help` fast)."""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, tuple[str, ...]]) -> None:
    """Let `package` offer names that live in its submodules, each submodule imported on first use.

    `exports` maps a submodule's short name to the names it lends the package, e.g.
    `{"planner": ("NoPath", "astar")}`: reading `rdbot.nav.astar` (or `from rdbot.nav import astar`)
    imports `rdbot.nav.planner` the first time, and never before. A submodule named like one of
    its exports (`rdbot.nav.waypoints` and its function `waypoints`) leaves the export on the
    package, not itself, whoever imports it first: as an eager `from .waypoints import waypoints`.
    """
    home = {name: f"{package}.{module}" for module, names in exports.items() for name in names}

    class _LazyPackage(types.ModuleType):
        def __getattr__(self, name: str) -> Any:
            module = home.get(name)
            if module is None:
                raise AttributeError(f"module {package!r} has no attribute {name!r}")
            value = getattr(importlib.import_module(module), name)
            setattr(self, name, value)  # later reads are plain attribute reads
            return value

        def __dir__(self) -> list[str]:
            return sorted({*super().__dir__(), *home})

        def __setattr__(self, name: str, value: Any) -> None:
            if isinstance(value, types.ModuleType) and home.get(name) == value.__name__:
                value = getattr(value, name)  # the import system binding the submodule: keep the export
            super().__setattr__(name, value)

    sys.modules[package].__class__ = _LazyPackage
