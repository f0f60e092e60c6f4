"""The notify protocol reaches a real unix datagram socket, as systemd's would."""

import socket

from rdbot.run.sdnotify import Notifier, watchdog_interval_s


def test_ready_and_watchdog_reach_the_notify_socket(tmp_path):
    path = str(tmp_path / "notify")
    server = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    server.bind(path)
    server.settimeout(5)
    notifier = Notifier(path)
    notifier.ready("driving")
    notifier.watchdog()
    assert server.recv(1024) == b"READY=1\nSTATUS=driving"
    assert server.recv(1024) == b"WATCHDOG=1"
    notifier.close()
    server.close()


def test_abstract_socket_names_are_supported():
    server = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    server.bind("\0rdbot-test-notify")
    server.settimeout(5)
    Notifier("@rdbot-test-notify").ready()
    assert server.recv(1024) == b"READY=1"
    server.close()


def test_without_systemd_nothing_is_sent(monkeypatch):
    monkeypatch.delenv("NOTIFY_SOCKET", raising=False)
    notifier = Notifier()
    assert not notifier.enabled
    notifier.ready()  # must not raise


def test_watchdog_interval_is_half_of_watchdog_usec(monkeypatch):
    monkeypatch.setenv("WATCHDOG_USEC", "30000000")
    monkeypatch.delenv("WATCHDOG_PID", raising=False)
    assert watchdog_interval_s() == 15.0
    monkeypatch.setenv("WATCHDOG_PID", "1")
    assert watchdog_interval_s() is None
