"""Every import in src/ follows docs/architecture.md's table of layers; its list of back edges is exact."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).parents[1]
SRC = ROOT / "src" / "rdbot"
DOC = ROOT / "docs" / "architecture.md"


def _table(heading: str) -> list[list[str]]:
    """The rows (cells stripped) of the first table after `heading` in docs/architecture.md."""
    text = DOC.read_text(encoding="utf-8")
    lines = text[text.index(heading) :].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


def _allowed() -> dict[str, set[str]]:
    return {
        package: {name.strip() for name in may.split(",") if name.strip()}
        for package, may in _table("## What each package may import")
    }


def _back_edges() -> set[tuple[str, str]]:
    return {(source, target) for source, target, _where, _why in _table("### Back edges still standing")}


def _package(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imports(path: Path) -> Iterator[str]:
    """Every rdbot package this module imports, at any depth of its code."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        for name in names:
            parts = name.split(".")
            if parts[0] == "rdbot" and len(parts) > 1:
                yield parts[1]


def _edges() -> set[tuple[str, str, str]]:
    edges = set()
    for path in sorted(SRC.rglob("*.py")):
        source = _package(path)
        for target in _imports(path):
            if target != source:
                edges.add((source, target, str(path.relative_to(SRC))))
    return edges


def test_every_package_is_in_the_table() -> None:
    packages = {_package(path) for path in SRC.rglob("*.py")} - {"__init__"}
    assert packages <= set(_allowed()), (
        f"add these to docs/architecture.md: {sorted(packages - set(_allowed()))}"
    )


def test_every_allowed_edge_points_at_a_known_package() -> None:
    allowed = _allowed()
    unknown = {(p, t) for p, targets in allowed.items() for t in targets if t not in allowed}
    assert not unknown


def test_the_allowed_edges_run_one_way() -> None:
    allowed = _allowed()
    seen: set[str] = set()
    for package in allowed:  # the table lists packages bottom to top: each imports only rows above it
        assert allowed[package] <= seen, (
            f"{package} may import {sorted(allowed[package] - seen)}, listed later"
        )
        seen.add(package)


def test_every_import_in_src_follows_the_table() -> None:
    allowed = _allowed()
    broken = {
        (source, target) for source, target, _where in _edges() if target not in allowed.get(source, set())
    }
    assert broken == _back_edges(), (
        f"new back edges: {sorted(broken - _back_edges())};"
        f" gone (delete their rows): {sorted(_back_edges() - broken)}"
    )
