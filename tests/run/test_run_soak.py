"""`rdbot scenario soak` for three minutes: the real-time stack under seeded faults, every invariant held.

The real processes (supervised brain, virtual base, the soak's null-modem), the real API and
sockets. Besides exit status 0, the figures must show that each watch was fed — faults of every
kind applied, silences the base saw, codes typed, deliveries, dashboards reconnected, memory
sampled — so no invariant holds merely because nothing was observed. Slow: start-up on a loaded
machine, three minutes of faults, then the last delivery.
"""

import json
import subprocess
import sys

from rdbot.run.soakplan import FaultKind, plan

SEED, MINUTES, KILL_EVERY = 4, 3, 60


def test_the_seed_plans_every_kind_of_fault_in_three_minutes():
    planned = {f.kind for f in plan(SEED, MINUTES, KILL_EVERY)}
    assert planned == set(FaultKind)


def test_a_three_minute_soak_holds_every_invariant(tmp_path):
    report = tmp_path / "soak.json"
    done = subprocess.run(
        [sys.executable, "-m", "rdbot", "scenario", "soak", "--minutes", str(MINUTES), "--kill-every",
         str(KILL_EVERY), "--seed", str(SEED), "--data", str(tmp_path / "soak"), "--json", str(report)],
        capture_output=True, text=True, timeout=2400,
    )
    outputs = sorted((tmp_path / "soak").glob("*.*"))
    logs = "".join(f"\n--- {p.name}\n{p.read_text()[-4000:]}" for p in outputs)
    assert done.returncode == 0, done.stdout + done.stderr + logs
    assert "invariants: all held" in done.stdout
    figures = json.loads(report.read_text())
    assert figures["violations"] == []
    assert all(figures["faults"][kind] >= 1 for kind in FaultKind), figures["faults"]
    assert figures["line"]["silences"] >= 1  # the base went past its watchdog without a command
    assert figures["orders"]["delivered"] >= 1 and figures["orders"]["codes_typed"] >= 1
    assert figures["orders"]["open"] == 0 and figures["collisions"] == 0
    assert figures["brain"]["workers"] >= 1 + figures["faults"]["kill"] and figures["brain"]["sampled"] >= 2
    assert figures["reconnects"]["made"] >= 1 and figures["dashboards_dropped"] >= 1
