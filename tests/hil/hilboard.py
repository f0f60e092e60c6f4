"""The test sketch (firmware/sim/test/boardtest) in the harness, driven command by command."""

from __future__ import annotations

from pathlib import Path

from rdbot.base.simavr import Harness


class Board:
    """The test sketch in the harness: send it a command, run simulated milliseconds, read its answer."""

    def __init__(self, elf: Path, **options: bool) -> None:
        self.harness = Harness(elf, **options)
        self.report = self.run_ms(300)  # past setup(): LCD initialised, "READY" sent
        assert self.take_tx() == b"READY\r\n"

    def set(self, command: str) -> None:
        self.harness.exchange([command])

    def run_ms(self, ms: float) -> dict[str, str]:
        self.report = self.harness.run(round(ms * 16000))
        self._tx = bytes.fromhex(self.report["tx"])
        return self.report

    def take_tx(self) -> bytes:
        tx, self._tx = self._tx, b""
        return tx

    def ask(self, data: bytes, ms: float = 5.0) -> bytes:
        """Send `data` to the sketch and return what it sent back within `ms` simulated ms."""
        self.set(f"uart {data.hex()}")
        self.run_ms(ms)
        return self.take_tx()

    def close(self) -> None:
        self.harness.close()
