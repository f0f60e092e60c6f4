"""A 4×4 keypad's wiring under gpiozero's MockFactory: closed keys join rows to columns electrically.

A column reads LOW when a chain of closed keys joins it to a row driven LOW (so three keys of a
row and a column make the fourth appear, as on a real matrix without diodes); otherwise its
pull-up holds it HIGH.
"""

from __future__ import annotations

from gpiozero.pins.mock import MockFactory, MockPin

from rdbot.brain.keymatrix import LAYOUT
from rdbot.brain.pins import BrainPins


class Wiring:
    """The keys held down on the mock keypad, and the levels they put on the column pins."""

    current: Wiring | None = None  # the wiring the mock pins report to

    def __init__(self, pins: BrainPins) -> None:
        self.rows = [f"GPIO{n}" for n in pins.keypad_rows]
        self.cols = [f"GPIO{n}" for n in pins.keypad_cols]
        self.pins: dict[str, MatrixPin] = {}
        self.closed: set[tuple[int, int]] = set()
        Wiring.current = self
        self.factory = MockFactory(pin_class=MatrixPin)

    def hold(self, *keys: str) -> None:
        """These keys, and only these, are closed from now on."""
        self.closed = {_where(key) for key in keys}
        self.refresh()

    def refresh(self) -> None:
        if not all(name in self.pins for name in (*self.rows, *self.cols)):
            return  # still being wired
        parent: dict[tuple[str, int], tuple[str, int]] = {}

        def find(node: tuple[str, int]) -> tuple[str, int]:
            while parent.get(node, node) != node:
                node = parent[node]
            return node

        for r, c in self.closed:
            parent[find(("r", r))] = find(("c", c))
        low_rows = {find(("r", r)) for r, name in enumerate(self.rows)
                    if self.pins[name].function == "output" and not self.pins[name].state}
        for c, name in enumerate(self.cols):
            pin = self.pins[name]
            if pin.function == "input":
                if find(("c", c)) in low_rows:
                    pin.drive_low()
                else:
                    pin.drive_high()


class MatrixPin(MockPin):
    """A mock pin that tells the wiring whenever a row changes."""

    def __init__(self, factory: MockFactory, info: object) -> None:
        super().__init__(factory, info)
        wiring = Wiring.current
        assert wiring is not None
        wiring.pins[self.info.name] = self

    def _set_function(self, value: str) -> None:
        super()._set_function(value)
        if Wiring.current is not None:
            Wiring.current.refresh()

    def _set_state(self, value: bool) -> None:
        super()._set_state(value)
        if Wiring.current is not None:
            Wiring.current.refresh()


def _where(key: str) -> tuple[int, int]:
    for r, row in enumerate(LAYOUT):
        if key in row:
            return r, row.index(key)
    raise ValueError(f"no key {key!r} on the keypad")
