"""The brain's 4×4 keypad on a Raspberry Pi's GPIO, through gpiozero: scanned, debounced, one request a press.

    keypad = GpioKeypad(BrainPins(), on_key=print)   # the Pi's own pin factory (lgpio, ...)
    keypad.start()                                   # a thread scans every 5 ms
    keypad.close()

Each scan drives one row LOW and leaves the other three floating (inputs), then reads the four
columns, pulled up: a closed key pulls its column LOW. Floating rows mean two keys of one column
never short a HIGH output to a LOW one. `rdbot.brain.keymatrix.KeyMatrix` debounces the scans;
each key it types becomes `key_request(key)`, the very request the dashboard's simulated keypad
sends. Tests pass gpiozero's `MockFactory` as `factory` and call `poll` with their own clock.
"""

from __future__ import annotations

import sys
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from typing import Any

from rdbot.brain.keymatrix import KeyMatrix, key_at
from rdbot.brain.pins import BrainPins
from rdbot.vocab import Actor, Request, Role

KEYPAD_ACTOR = Actor(Role.SYSTEM, "keypad")  # the robot's own keypad: whoever stands at the hatch
SCAN_PERIOD_S = 0.005


class KeypadUnavailable(RuntimeError):
    """No GPIO to read the keypad from (not a Raspberry Pi, or no pin library); the message is one line."""


def key_request(key: str) -> Request:
    """The brain request for one key typed on the robot's keypad."""
    return Request("keypad", KEYPAD_ACTOR, {"key": key})


def keypad_pins(brain_settings: Mapping[str, Any]) -> BrainPins:
    """The keypad's pins (the site's [brain.pins]), once this machine is known to have GPIO:
    ValueError for a bad pin, KeypadUnavailable for no GPIO, each in one line."""
    pins = BrainPins.from_settings(brain_settings)
    default_factory()
    return pins


def default_factory() -> Any:
    """gpiozero's pin factory for this machine (GPIOZERO_PIN_FACTORY, else the Pi's), or KeypadUnavailable."""
    try:
        from gpiozero import Device
        from gpiozero.exc import BadPinFactory
    except ImportError:
        raise KeypadUnavailable("the GPIO keypad needs gpiozero: pip install gpiozero") from None
    try:
        with warnings.catch_warnings():  # a "falling back from ..." per library tried
            warnings.simplefilter("ignore")
            Device.ensure_pin_factory()
    except BadPinFactory as exc:
        raise KeypadUnavailable(
            f"no GPIO on this machine (gpiozero: {exc.args[0] if exc.args else 'no pin factory'}): "
            "the keypad needs a Raspberry Pi (GPIOZERO_PIN_FACTORY=mock to try it without one)"
        ) from None
    return Device.pin_factory


class GpioKeypad:
    """The keypad's pins and its scanning thread; `on_key` gets each key typed (from that thread)."""

    def __init__(self, pins: BrainPins, on_key: Callable[[str], None], *, factory: Any = None,
                 matrix: KeyMatrix | None = None) -> None:
        self._factory = factory if factory is not None else default_factory()
        self._on_key = on_key
        self._matrix = matrix or KeyMatrix()
        self._rows = [self._factory.pin(n) for n in pins.keypad_rows]
        self._cols = [self._factory.pin(n) for n in pins.keypad_cols]
        for pin in self._rows:
            pin.function = "input"  # floating until its turn
        for pin in self._cols:
            pin.function = "input"
            pin.pull = "up"
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def scan(self) -> frozenset[str]:
        """The keys whose contacts are closed now."""
        closed = set()
        for r, row in enumerate(self._rows):
            row.function = "output"
            row.state = False
            for c, col in enumerate(self._cols):
                if not col.state:
                    closed.add(key_at(r, c))
            row.function = "input"
        return frozenset(closed)

    def poll(self, now: float) -> list[str]:
        """Scan once at `now`, hand each key typed to `on_key`, and return them."""
        keys = self._matrix.update(now, self.scan())
        for key in keys:
            self._on_key(key)
        return keys

    def start(self) -> None:
        """Scan every 5 ms in a daemon thread until `close`."""
        self._thread = threading.Thread(target=self._run, name="gpio-keypad", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(SCAN_PERIOD_S):
            try:
                self.poll(time.monotonic())
            except Exception as exc:  # a GPIO error must not take the brain down: say it, keep scanning
                print(f"rdbot brain: keypad scan failed: {exc}", file=sys.stderr, flush=True)
                self._stop.wait(1.0)

    def close(self) -> None:
        """Stop scanning and release the pins."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        for pin in (*self._rows, *self._cols):
            pin.close()
