"""The brain's outputs tick for tick on recorded inputs: a digest that says whether two brains behave alike.

Run: `python bench/brain_outputs.py --inputs FILE [--seed 1] [--dump FILE]`.

If `--inputs` does not exist yet, the standard scenario (bench/scenario.py's lock-step run: floor-f,
six people, three deliveries) is run once and every brain tick's inputs are kept there (a pickle:
the tick's time, telemetry bytes, marker detections and requests). Then a fresh `BrainService`
(core and store, a seeded `Chance` so that delivery codes and audit ids repeat) is fed those ticks
at their times, and each tick's outputs - the command bytes, the messages, the records for the
store, the errors - and every 50th tick's status snapshot are digested; the digest, the ticks and
the CPU seconds of the replay are printed. A speed-up that leaves the brain's behaviour alone
leaves the digest as it was: replay the same inputs with another tree's code
(`PYTHONPATH=<other checkout>/src python bench/brain_outputs.py --inputs FILE`) and compare the
lines; `--dump` writes the digested lines, to find the first tick where two brains part.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pickle
import tempfile
import time
from pathlib import Path
from typing import Any

import baseline
from rdbot.brain.core import BrainCore
from rdbot.chance import Seeded
from rdbot.run.service import BrainService
from rdbot.sites import demo_site
from rdbot.store import Store

SNAPSHOT_EVERY = 50  # ticks between status snapshots in the digest


class Tap:
    """A link that keeps what the brain writes to the base."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def write(self, data: bytes) -> None:
        """Keep `data`."""
        self.sent.append(bytes(data))

    def read(self) -> bytes:
        """Nothing ever arrives."""
        return b""

    def close(self) -> None:
        """Nothing to release."""


def record(path: Path, seed: int) -> None:
    """Run the standard scenario and keep each brain tick's inputs in `path`."""
    import scenario  # bench/scenario.py: its run, its recording of the brain's ticks

    with tempfile.TemporaryDirectory(prefix="rdbot-outputs-") as tmp:
        _result, _cpu, ticks = scenario.full_stack(scenario._options(seed, "fixed"), Path(tmp))
    path.write_bytes(pickle.dumps([tick[:4] for tick in ticks]))


def replay(ticks: list[tuple[Any, ...]]) -> tuple[list[str], float]:
    """The digested lines of a fresh brain fed `ticks`, and the CPU seconds the ticks took."""
    site = demo_site()
    lines: list[str] = []
    cpu = 0.0
    with tempfile.TemporaryDirectory(prefix="rdbot-outputs-") as tmp:
        store = Store(Path(tmp) / "brain.sqlite")
        clock = [0.0]
        tap = Tap()
        service = BrainService(site, BrainCore(site, chance=Seeded(7)), store, tap, lambda: clock[0],
                               simulation=True)
        for k, (now, telemetry, detections, requests) in enumerate(ticks):
            clock[0] = now
            began = time.process_time()
            out = service.tick(telemetry, detections, requests)
            cpu += time.process_time() - began
            messages = [(m.action, m.data, m.room, m.staff_only, m.public) for m in out.messages]
            lines.append(repr((k, out.command, messages, [(r.kind, r.data, r.at) for r in out.records],
                               out.errors)))
            if k % SNAPSHOT_EVERY == 0:
                lines.append(json.dumps(service.snapshot(), sort_keys=True, default=repr))
        lines.append(repr(b"".join(tap.sent)))
        store.close()
    return lines, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--inputs", type=Path, required=True, help="the recorded inputs (made if missing)")
    parser.add_argument("--seed", type=int, default=1, help="the scenario's seed when recording (default 1)")
    parser.add_argument("--dump", type=Path, help="write the digested lines here")
    args = parser.parse_args()
    if not args.inputs.exists():
        record(args.inputs, args.seed)
    ticks = pickle.loads(args.inputs.read_bytes())  # noqa: S301 - a file this script wrote
    lines, cpu = replay(ticks)
    text = "\n".join(lines)
    if args.dump:
        args.dump.write_text(text)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    print(f"brain outputs over {len(ticks)} ticks: digest {digest}")
    print(f"replay CPU {cpu:.2f} s for {ticks[-1][0]:.0f} s simulated")


if __name__ == "__main__":
    baseline.main_or_compare(main)
