"""The supervisor restarts a worker that crashes or hangs, and stops when it exits cleanly.

Workers are real processes: a script, or a fork of the test process running a function.
"""

import sys
import textwrap
import time

import pytest

from rdbot.run.supervisor import Heartbeat, supervise, wait_for_checks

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


def _forked(tmp_path, crash_first: bool):
    """A function worker: counts its runs, waits for the checks, says ready, beats, exits (crashing once)."""
    runs = tmp_path / "runs"

    def work() -> int:
        n = int(runs.read_text()) + 1 if runs.exists() else 1
        runs.write_text(str(n))
        wait_for_checks()
        (tmp_path / f"past-checks-{n}").touch()
        beat = Heartbeat.from_env()
        beat.ready()
        beat.beat()
        return 3 if crash_first and n == 1 else 0

    return work


def test_a_forked_worker_goes_past_the_checks_once_they_pass_and_is_restarted_without_them(tmp_path):
    checked = []
    status = supervise(_forked(tmp_path, crash_first=True), watchdog_s=5, startup_s=5, max_restarts=3,
                       log=lambda _: None, checks=lambda: checked.append(True))
    assert status == 0 and checked == [True]  # checked once, not again for the restart
    assert (tmp_path / "runs").read_text() == "2"
    assert (tmp_path / "past-checks-1").exists() and (tmp_path / "past-checks-2").exists()


def test_checks_that_fail_end_the_forked_worker_before_it_goes_on(tmp_path):
    def refuse() -> None:
        deadline = time.monotonic() + 60  # a hang guard
        while not (tmp_path / "runs").exists() and time.monotonic() < deadline:
            time.sleep(0.01)  # until the worker has started and waits for the checks
        raise ValueError("--site: no such site")

    with pytest.raises(ValueError, match="--site"):
        supervise(_forked(tmp_path, crash_first=False), watchdog_s=5, startup_s=5, log=lambda _: None,
                  checks=refuse)
    assert not (tmp_path / "past-checks-1").exists()


def test_checks_come_before_a_command_worker_which_cannot_wait_for_them(tmp_path):
    def refuse() -> None:
        raise ValueError("--port: in use")

    script = tmp_path / "worker.py"
    script.write_text(WORKER)
    with pytest.raises(ValueError, match="--port"):
        supervise([sys.executable, str(script), str(tmp_path / "runs"), "ok"], log=lambda _: None,
                  checks=refuse)
    assert not (tmp_path / "runs").exists()
