"""The mission's transition table in the code and in docs/missions.md are the same, row for row."""

from __future__ import annotations

from pathlib import Path

import pytest

from rdbot.mission import MissionState
from rdbot.mission.table import TRANSITIONS, Effect, IllegalTrigger, Trigger, transition

DOC = Path(__file__).parents[2] / "docs" / "missions.md"


def _doc_rows() -> dict[tuple[MissionState, Trigger], tuple[MissionState, tuple[Effect, ...]]]:
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("## States") :]
    lines = section[section.index("| from | trigger |") :].splitlines()
    rows: dict[tuple[MissionState, Trigger], tuple[MissionState, tuple[Effect, ...]]] = {}
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        assert len(cells) == 5, f"docs/missions.md: a table row needs 5 cells: {line}"
        state, trigger, _when, to, effects = cells
        key = (MissionState(state), Trigger(trigger))
        assert key not in rows, f"docs/missions.md repeats the row {state} × {trigger}"
        rows[key] = (MissionState(to), tuple(Effect(e.strip()) for e in effects.split(",") if e.strip()))
    return rows


def test_the_document_and_the_code_hold_the_same_rows() -> None:
    doc = _doc_rows()
    code = {key: (row.to, row.effects) for key, row in TRANSITIONS.items()}
    assert sorted(doc) == sorted(code), "rows differ between docs/missions.md and TRANSITIONS"
    for key, row in code.items():
        assert doc[key] == row, f"row {key[0]} × {key[1]}: document {doc[key]}, code {row}"


def test_every_trigger_and_effect_is_used_and_every_state_is_reachable() -> None:
    assert {trigger for _, trigger in TRANSITIONS} == set(Trigger)
    assert {effect for row in TRANSITIONS.values() for effect in row.effects} == set(Effect)
    assert {row.to for row in TRANSITIONS.values()} == set(MissionState)


def test_an_illegal_trigger_names_the_state_and_the_trigger() -> None:
    with pytest.raises(IllegalTrigger, match="kitchen_loaded in state MISSION_IDLE"):
        transition(MissionState.MISSION_IDLE, Trigger.KITCHEN_LOADED)


def test_the_mission_changes_state_only_through_the_table() -> None:
    package = Path(__file__).parents[2] / "src" / "rdbot" / "mission"
    assignments = [
        f"{path.name}: {line.strip()}"
        for path in sorted(package.glob("*.py"))
        for line in path.read_text(encoding="utf-8").splitlines()
        if "self._state =" in line
    ]
    assert assignments == [
        "machine.py: self._state = _S.MISSION_IDLE",
        "machine.py: self._state = row.to",
        "restart.py: self._state = saved.state  # not a transition: the saved state is loaded as it was",
    ]
