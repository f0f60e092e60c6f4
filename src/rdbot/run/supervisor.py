"""The brain's 30 s watchdog: a parent process restarts a worker whose loop stops beating.

The worker says "ready" once (`Heartbeat.ready()`, when it serves) and then beats at each healthy
loop turn. Before ready, start-up may take up to `startup_s`; after, `watchdog_s` of silence is a
hang: SIGKILL and restart. The supervisor tells systemd READY on the worker's ready and feeds
systemd's watchdog with the worker's beats. A worker that exits with status 2 (a user mistake:
a bad site, a missing port) is not restarted; the mistake would only repeat.

The worker is a command (`argv`, a new program) or a function: then each worker is a fork of the
supervisor, running that function and exiting with the status it returns; nothing of an old
worker survives in a new one. `rdbot brain` forks, with `checks`: the supervisor checks the
command line while its first worker loads its libraries, and the worker goes on past
`wait_for_checks()` only once they passed (two cores start it in about the time of the longer).
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rdbot.run.sdnotify import Notifier

HEARTBEAT_ENV = "RDBOT_HEARTBEAT_FD"
CHECKS_ENV = "RDBOT_CHECKS_FD"  # a forked worker's end of the pipe that says the checks passed
READY, BEAT, CHECKED = b"R", b".", b"C"
USER_MISTAKE = 2  # the exit status of `rdbot` for a one-line user error (rdbot.cli.CliError)


class Heartbeat:
    """The worker's side: `beat()` after each healthy loop turn (cheap; throttled to 4 per second)."""

    def __init__(self, fd: int | None, clock: Callable[[], float] = time.monotonic) -> None:
        self._fd = fd
        self._clock = clock
        self._last = float("-inf")

    @classmethod
    def from_env(cls) -> Heartbeat:
        """The heartbeat pipe the supervisor passed down, or a silent one when run unsupervised."""
        value = os.environ.get(HEARTBEAT_ENV)
        return cls(int(value) if value and value.isdigit() else None)

    def ready(self) -> None:
        """Say "serving now" to the supervisor (once, when start-up is over)."""
        self._send(READY)

    def beat(self) -> None:
        """Say "still alive" to the supervisor."""
        now = self._clock()
        if now - self._last < 0.25:
            return
        self._last = now
        self._send(BEAT)

    def _send(self, signal_byte: bytes) -> None:
        if self._fd is None:
            return
        try:
            os.write(self._fd, signal_byte)
        except BlockingIOError:
            pass  # the pipe is full of beats the supervisor has not read yet: it knows we live
        except OSError:
            self._fd = None  # the supervisor is gone


@dataclass(frozen=True, slots=True)
class Exit:
    """How a supervised worker ended."""

    returncode: int
    hung: bool


Worker = Sequence[str] | Callable[[], int]
"""A worker: the command to run, or the function a forked process runs (its result: the exit status)."""


def wait_for_checks() -> None:
    """In a forked worker: return once the supervisor's checks passed (at once if it runs none);
    exit quietly if they failed (the supervisor says why)."""
    value = os.environ.pop(CHECKS_ENV, None)
    if value is None:
        return
    fd = int(value)
    try:
        passed = os.read(fd, 1) == CHECKED
    finally:
        os.close(fd)
    if not passed:
        raise SystemExit(0)


class _Forked:
    """A fork of this process running `work()` with the heartbeat pipe `beat_fd`; Popen's few methods.

    `checks` is a pipe (read end, write end) whose read end the worker waits on (`wait_for_checks`).
    """

    def __init__(self, work: Callable[[], int], beat_fd: int, read_fd: int,
                 checks: tuple[int, int] | None) -> None:
        sys.stdout.flush()
        sys.stderr.flush()
        self.returncode: int | None = None
        stops = {signal.SIGTERM, signal.SIGINT}  # held over the fork: the supervisor's handlers are not
        signal.pthread_sigmask(signal.SIG_BLOCK, stops)  # the child's, and a stop meanwhile waits for its own
        try:
            self.pid = os.fork()
        except OSError:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
            raise
        if self.pid == 0:
            if checks is not None:
                os.close(checks[1])
                os.environ[CHECKS_ENV] = str(checks[0])
            _run_forked(work, beat_fd, read_fd, stops)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self) -> int:
        if self.returncode is None:
            self.returncode = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            os.kill(self.pid, signal.SIGKILL)


def _run_forked(work: Callable[[], int], beat_fd: int, read_fd: int, stops: set[signal.Signals]) -> None:
    """The forked worker's whole life: `work()`, then exit with its status (1 if it raised). `stops` are
    the signals blocked over the fork, unblocked once the worker's own handlers are in place."""
    status: object = 1
    try:
        os.close(read_fd)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the supervisor's handlers are not the worker's
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
        os.environ.pop("NOTIFY_SOCKET", None)  # the supervisor speaks to systemd, not the worker
        os.environ[HEARTBEAT_ENV] = str(beat_fd)
        status = work()
    except SystemExit as exc:  # as the interpreter exits: None is 0, a message is printed and is 1
        status = exc.code
        if status is None:
            status = 0
        elif not isinstance(status, int):
            print(status, file=sys.stderr)
            status = 1
    except KeyboardInterrupt:
        status = 130
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status if isinstance(status, int) else 1)


def run_once(
    worker: Worker, watchdog_s: float, notifier: Notifier, log: Callable[[str], None],
    startup_s: float = 120.0, checks: Callable[[], None] | None = None,
) -> Exit:
    """Start the worker, feed systemd while it beats, SIGKILL it if it is silent for too long.

    `checks` run here while a forked worker starts (before a command, which cannot wait for them);
    what they raise ends the worker and is raised here."""
    if checks is not None and not callable(worker):
        checks()
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    gate = os.pipe() if checks is not None and callable(worker) else None
    child: subprocess.Popen[bytes] | _Forked
    if callable(worker):
        child = _Forked(worker, write_fd, read_fd, gate)
    else:
        env = {**os.environ, HEARTBEAT_ENV: str(write_fd)}
        env.pop("NOTIFY_SOCKET", None)  # the supervisor speaks to systemd, not the worker
        child = subprocess.Popen(list(worker), pass_fds=(write_fd,), env=env)
    os.close(write_fd)
    ready = False
    try:
        if gate is not None and checks is not None:
            os.close(gate[0])
            checks()  # meanwhile the worker loads its libraries
            with contextlib.suppress(BrokenPipeError):  # the worker died: its status is read below
                os.write(gate[1], CHECKED)
        last_beat = time.monotonic()
        while True:
            readable, _, _ = select.select([read_fd], [], [], 1.0)
            if readable:
                signals = os.read(read_fd, 4096)
                if not signals:  # EOF: the worker exited
                    return Exit(child.wait(), hung=False)
                last_beat = time.monotonic()
                if not ready and READY in signals:
                    notifier.ready("brain serving")
                    ready = True
                if ready:
                    notifier.watchdog()
            elif time.monotonic() - last_beat > (watchdog_s if ready else startup_s):
                what = "loop" if ready else "start-up"
                limit = watchdog_s if ready else startup_s
                log(f"brain {what} silent for {limit:.0f} s: panic reset (SIGKILL pid {child.pid})")
                child.kill()
                return Exit(child.wait(), hung=True)
            elif child.poll() is not None:
                return Exit(child.returncode, hung=False)
    finally:
        os.close(read_fd)
        if gate is not None:
            os.close(gate[1])
        if child.poll() is None:
            child.kill()
            child.wait()


def supervise(
    worker: Worker,
    *,
    watchdog_s: float = 30.0,
    startup_s: float = 120.0,
    max_restarts: int | None = None,
    log: Callable[[str], None] = lambda text: print(f"rdbot supervisor: {text}", file=sys.stderr),
    checks: Callable[[], None] | None = None,
) -> int:
    """Run `worker` until it exits cleanly, restarting it after a crash or a hang.

    Returns the worker's last exit status. SIGTERM/SIGINT to the supervisor stop the worker too.
    `checks` run once, beside the first (forked) worker's start: see the module docstring.
    The pause before a restart grows with quick successive failures and resets after a worker
    that ran for a minute.
    """
    notifier = Notifier()
    restarts = 0
    stopping = False

    def _stop(signum: int, _frame: object) -> None:
        nonlocal stopping
        stopping = True
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, _stop) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        while True:
            started = time.monotonic()
            try:
                result = run_once(worker, watchdog_s, notifier, log, startup_s, checks)
                checks = None
            except KeyboardInterrupt:
                return 0
            if stopping or (result.returncode in (0, USER_MISTAKE) and not result.hung):
                return result.returncode
            restarts += 1
            quick = 1 if time.monotonic() - started > 60.0 else restarts
            if max_restarts is not None and restarts > max_restarts:
                log(f"giving up after {max_restarts} restarts")
                return result.returncode or 1
            why = "hung" if result.hung else f"exited with status {result.returncode}"
            log(f"brain {why}; restart {restarts}, resuming from the store")
            time.sleep(min(5.0, 0.5 * quick))
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        notifier.close()
