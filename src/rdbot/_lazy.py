"""Lazy imports: a package's names, or a whole module, loaded on first use (keeps start-up fast).

`lazy_exports` lends a package the names of its submodules (`rdbot --help` imports no numpy);
`lazy_module` stands for a module until its first attribute is read (`rdbot sim` serves its
dashboard before the simulator's numba kernels load).
"""

from __future__ import annotations

import importlib
import importlib.util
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
            if name in home and isinstance(value, types.ModuleType) and home[name] == value.__name__:
                value = getattr(value, name)  # the import system binding the submodule: keep the export
            super().__setattr__(name, value)

    sys.modules[package].__class__ = _LazyPackage


def lazy_module(name: str) -> types.ModuleType:
    """The module `name`, run on the first read of one of its attributes rather than now.

    `world = lazy_module("rdbot.sim.world")` at the top of a module, then `world.World(...)` where
    it is needed: the import (and what it imports: numba) happens at that first read, and later
    reads are plain attribute reads. Already imported, it is returned as it is. Not for a module
    that two threads may read first at once: `importlib.util.LazyLoader`, under it, shows the
    second one a module half run (Python 3.11); import it in the function that needs it instead.
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"no module named {name!r}", name=name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    parent, _, child = name.rpartition(".")
    if parent:
        setattr(sys.modules[parent], child, module)  # as the import system binds a submodule
    return module
