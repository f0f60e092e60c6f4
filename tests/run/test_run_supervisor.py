"""The supervisor restarts a worker that crashes or hangs, and stops when it exits cleanly."""

import sys
import textwrap

from rdbot.run.supervisor import supervise

WORKER = textwrap.dedent(
    """
    import pathlib, sys, time
    from rdbot.run.supervisor import Heartbeat
    runs = pathlib.Path(sys.argv[1])
    n = int(runs.read_text()) + 1 if runs.exists() else 1
    runs.write_text(str(n))
    beat = Heartbeat.from_env()
    mode = sys.argv[2]
    if n < 3 and mode == "hang-starting":
        time.sleep(3600)
    beat.ready()
    for _ in range(3):
        beat.beat(); time.sleep(0.3)
    if n < 3 and mode == "hang":
        time.sleep(3600)
    if n < 3 and mode in ("crash", "mistake"):
        sys.exit(3 if mode == "crash" else 2)
    """
)


def _run(tmp_path, mode):
    script = tmp_path / "worker.py"
    script.write_text(WORKER)
    runs = tmp_path / "runs"
    logs = []
    status = supervise(
        [sys.executable, str(script), str(runs), mode], watchdog_s=1.5, startup_s=2.5, max_restarts=5,
        log=logs.append,
    )
    return status, int(runs.read_text()), logs


def test_a_hung_worker_is_killed_and_restarted(tmp_path):
    status, runs, logs = _run(tmp_path, "hang")
    assert status == 0
    assert runs == 3
    assert sum("panic reset" in line for line in logs) == 2


def test_a_crashed_worker_is_restarted(tmp_path):
    status, runs, logs = _run(tmp_path, "crash")
    assert (status, runs) == (0, 3)
    assert any("exited with status 3" in line for line in logs)


def test_a_clean_exit_is_not_restarted(tmp_path):
    status, runs, _ = _run(tmp_path, "ok")
    assert (status, runs) == (0, 1)


def test_a_start_up_that_never_gets_ready_is_killed_after_its_grace(tmp_path):
    status, runs, logs = _run(tmp_path, "hang-starting")
    assert (status, runs) == (0, 3)
    assert sum("start-up silent" in line for line in logs) == 2


def test_a_user_mistake_is_not_restarted(tmp_path):
    status, runs, _ = _run(tmp_path, "mistake")
    assert (status, runs) == (2, 1)
