"""The brain's GPIO keypad under gpiozero's MockFactory: presses, bounce, two keys, a stuck key, phantoms."""

from __future__ import annotations

import asyncio
import contextlib
import os
import socket
import subprocess
import sys
import threading
import time
import tty
from collections.abc import Iterator
from pathlib import Path

import pytest
from keypad_wiring import Wiring

from rdbot.brain.config import BrainConfig
from rdbot.brain.keymatrix import KeyMatrix
from rdbot.brain.pins import BrainPins
from rdbot.protocol import SerialLink
from rdbot.run.actors import Delays
from rdbot.run.gpio_keypad import KEYPAD_ACTOR, GpioKeypad, KeypadUnavailable, default_factory, key_request
from rdbot.run.lockstep import SimOptions, Simulation
from rdbot.run.realtime import serve_brain
from rdbot.sites import demo_site

PINS = BrainPins()


class Pad:
    """The GPIO keypad on a mock wiring, scanned every 5 ms of a virtual clock."""

    def __init__(self) -> None:
        self.wiring = Wiring(PINS)
        self.typed: list[str] = []
        self.keypad = GpioKeypad(PINS, self.typed.append, factory=self.wiring.factory)
        self.now = 0.0

    def scan_for(self, seconds: float, *keys: str) -> list[str]:
        """Hold `keys` (nothing else) for `seconds`, scanning; the keys typed meanwhile."""
        self.wiring.hold(*keys)
        typed = []
        end = self.now + seconds
        while self.now < end - 1e-9:
            typed += self.keypad.poll(self.now)
            self.now += 0.005
        return typed


@pytest.fixture
def pad() -> Iterator[Pad]:
    p = Pad()
    yield p
    p.keypad.close()


def test_each_key_of_the_layout(pad: Pad) -> None:
    for key in "123A456B789C*0#D":
        assert pad.scan_for(0.1, key) == [key]
        assert pad.scan_for(0.1) == []
    assert pad.typed == list("123A456B789C*0#D")


def test_a_press_types_once_after_the_debounce(pad: Pad) -> None:
    assert pad.scan_for(0.015, "5") == []  # not yet 20 ms stable
    assert pad.scan_for(0.5, "5") == ["5"]
    assert pad.scan_for(0.1) == []
    assert pad.scan_for(0.1, "5") == ["5"]  # pressed again: typed again


def test_contact_bounce_is_one_press(pad: Pad) -> None:
    typed = []
    for _ in range(5):  # 5 ms closed, 5 ms open, five times: a bouncing contact
        typed += pad.scan_for(0.005, "8") + pad.scan_for(0.005)
    typed += pad.scan_for(0.2, "8")
    for _ in range(4):  # the release bounces too
        typed += pad.scan_for(0.005) + pad.scan_for(0.005, "8")
    typed += pad.scan_for(0.2)
    assert typed == ["8"]


def test_two_keys_at_once_type_once_each(pad: Pad) -> None:
    assert pad.scan_for(0.3, "1", "6") == ["1", "6"]
    assert pad.scan_for(0.1) == []


def test_rollover_types_in_pressing_order(pad: Pad) -> None:
    assert pad.scan_for(0.1, "9") == ["9"]
    assert pad.scan_for(0.1, "9", "3") == ["3"]
    assert pad.scan_for(0.1, "3") == []


def test_a_stuck_key_types_one_key_and_the_others_still_work(pad: Pad) -> None:
    assert pad.scan_for(10.0, "0") == ["0"]  # held for ten seconds: one key, not a stream
    assert pad.scan_for(0.1, "0", "4") == ["4"]
    assert pad.scan_for(0.1, "0") == []


def test_three_keys_make_a_phantom_and_type_nothing(pad: Pad) -> None:
    assert pad.keypad.scan() == frozenset()
    pad.wiring.hold("1", "2", "4")
    assert pad.keypad.scan() == frozenset("1245")  # 5 appears: rows 1-2 and columns 1-2 joined
    assert pad.scan_for(0.3, "1", "2", "4") == []


def test_keys_become_the_dashboards_keypad_requests() -> None:
    request = key_request("7")
    assert (request.action, request.actor, dict(request.fields)) == ("keypad", KEYPAD_ACTOR, {"key": "7"})


def test_the_right_code_typed_on_the_keypad_opens_the_hatch(tmp_path: Path) -> None:
    never = Delays(load_tray=(1.0, 1.0), confirm_loaded=(1.0, 1.0), start_typing=(1e6, 1e6))
    sim = Simulation(demo_site(), tmp_path / "rdbot.sqlite", SimOptions(orders=("F-032",), delays=never))
    pad = Wiring(PINS)
    keypad = GpioKeypad(PINS, lambda key: sim.request(key_request(key)), factory=pad.factory)
    try:
        assert sim.run_for(900.0, until=lambda: sim.state == "WAITING_DELIVERY")
        code = next(m.data["code"] for _, m in sim.messages if m.action == "order_code")
        for key in [*code, "*"]:
            for held in (key, None):  # press for 100 ms, release for 100 ms, scanning every 5 ms
                pad.hold(*([held] if held else []))
                end = sim.now + 0.1
                while sim.now < end:
                    keypad.poll(sim.now)
                    sim.step()
        assert sim.run_for(5.0, until=lambda: sim.world.hatch_open)
        assert sim.world.lcd[0].startswith("Code OK!")
    finally:
        keypad.close()
        sim.close()


def test_pins_from_the_site_file() -> None:
    pins = BrainPins.from_settings({"pins": {"keypad_rows": [17, 27, 22, 23], "keypad_cols": [24, 25, 5, 6]}})
    assert pins.keypad_rows == (17, 27, 22, 23)
    assert BrainConfig.from_settings({"pins": {"keypad_rows": [17, 27, 22, 23]}}) == BrainConfig()
    for bad, says in (({"keypad_rows": [5, 6, 13]}, "4 BCM pins"),
                      ({"keypad_cols": [14, 16, 20, 21]}, "UART"),
                      ({"keypad_cols": [12, 16, 20, 5]}, "twice"),
                      ({"keypad_rows": [5, 6, 13, 40]}, "0-27"),
                      ({"keypad_pins": [1]}, "unknown setting 'brain.pins.keypad_pins'")):
        with pytest.raises(ValueError, match=says):
            BrainPins.from_settings({"pins": bad})


def test_matrix_refuses_a_key_not_on_the_keypad() -> None:
    with pytest.raises(ValueError, match="no key 'E'"):
        KeyMatrix().update(0.0, {"E"})


@pytest.mark.skipif(Path("/proc/device-tree/model").exists(), reason="this machine may have GPIO")
def test_without_a_pi_there_is_no_gpio(monkeypatch: pytest.MonkeyPatch) -> None:
    from gpiozero import Device

    monkeypatch.delenv("GPIOZERO_PIN_FACTORY", raising=False)
    monkeypatch.setattr(Device, "pin_factory", None)
    with pytest.raises(KeypadUnavailable, match="needs a Raspberry Pi") as caught:
        default_factory()
    assert "\n" not in str(caught.value)


def test_rdbot_brain_without_a_pi_says_so_and_exits_2(tmp_path: Path) -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    env = {k: v for k, v in os.environ.items() if k != "GPIOZERO_PIN_FACTORY"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2] / "src")
    done = subprocess.run([sys.executable, "-m", "rdbot", "brain", "--serial", os.ttyname(slave),
                           "--keypad", "gpio", "--data", str(tmp_path), "--port", str(_free_port())],
                          capture_output=True, text=True, env=env, timeout=60)
    os.close(master)
    os.close(slave)
    if Path("/proc/device-tree/model").exists():
        pytest.skip("this machine may have GPIO")
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "needs a Raspberry Pi" in done.stderr


def test_the_brain_hears_the_gpio_keypad(tmp_path: Path) -> None:
    """serve_brain with the keypad on mock pins: a key with no delivery waiting is refused, in the log."""
    master, slave = os.openpty()
    tty.setraw(slave)
    port = _free_port()
    wiring = Wiring(PINS)
    loop = asyncio.new_event_loop()
    ready = threading.Event()
    said: list[str] = []  # the brain's log
    brain = loop.create_task(serve_brain(
        demo_site(), SerialLink.open(os.ttyname(slave)), tmp_path, port=port,
        keypad=lambda on_key: GpioKeypad(PINS, on_key, factory=wiring.factory),
        on_ready=lambda _: ready.set(), log=said.append))
    def run() -> None:
        with contextlib.suppress(asyncio.CancelledError):
            loop.run_until_complete(brain)
        loop.close()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        assert ready.wait(60)
        wiring.hold("5")
        time.sleep(0.2)  # the keypad's thread scans every 5 ms: 20 ms to settle
        wiring.hold()
        deadline = time.monotonic() + 30
        while not any("keypad: key 5 refused" in line for line in said) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert any("no delivery is waiting" in line for line in said), said
    finally:
        loop.call_soon_threadsafe(brain.cancel)
        thread.join(10)
        os.close(master)
        os.close(slave)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]
