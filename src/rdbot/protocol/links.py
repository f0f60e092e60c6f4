"""Links that carry the wire's bytes (the shell side): the `Link` interface, serial ports, pty pairs."""

from __future__ import annotations

import errno
import os
import select
import stat
import tty
from types import TracebackType
from typing import Protocol, Self

import serial
from serial.tools import list_ports

DEFAULT_BAUD = 115200
_READ_SIZE = 65536


class LinkError(OSError):
    """A link cannot be opened or used; the message says which port and what to do."""


class Link(Protocol):
    """A byte pipe to the other controller. `read` never blocks: it returns what has arrived."""

    def write(self, data: bytes) -> None:
        """Send all of `data`."""

    def read(self) -> bytes:
        """The bytes that have arrived since the last read (b"" when none)."""

    def close(self) -> None:
        """Release the link; further reads and writes raise `LinkError`."""


class _Closing:
    """`with link: ...` closes the link at the end of the block."""

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()  # type: ignore[attr-defined]  # every subclass defines close()


def _ports_here() -> str:
    names = sorted(port.device for port in list_ports.comports())
    return ", ".join(names) if names else "none found"


class SerialLink(_Closing):
    """A real UART (or any tty) through pyserial: 8N1, non-blocking reads, exclusive access."""

    def __init__(self, port: serial.Serial) -> None:
        self._port = port

    @property
    def name(self) -> str:
        """The device path this link opened."""
        return str(self._port.port)

    def fileno(self) -> int:
        """The port's file descriptor, for an event loop's reader (e.g. asyncio's add_reader)."""
        return self._port.fileno()

    @classmethod
    def open(cls, port: str, baud: int = DEFAULT_BAUD) -> SerialLink:
        """Open `port` (e.g. /dev/ttyUSB0) at `baud`, 8N1; raises `LinkError` saying what is wrong."""
        try:
            mode = os.stat(port).st_mode
        except FileNotFoundError:
            raise LinkError(
                f"serial port {port} does not exist: check the cable and the name"
                f" (ports here: {_ports_here()})"
            ) from None
        except OSError as exc:
            raise LinkError(f"serial port {port} cannot be examined: {exc.strerror}") from None
        if not stat.S_ISCHR(mode):
            raise LinkError(
                f"{port} is not a serial port (not a character device): give a tty such as /dev/ttyUSB0"
            )
        try:
            link = serial.Serial(
                port, baud, bytesize=serial.EIGHTBITS, parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE, timeout=0, exclusive=True,
            )
        except serial.SerialException as exc:
            raise LinkError(_open_problem(port, exc)) from None
        except ValueError as exc:
            raise LinkError(f"serial port {port}: {exc}") from None
        return cls(link)

    def write(self, data: bytes) -> None:
        """Send all of `data` (blocks until the driver has taken it)."""
        try:
            self._port.write(data)
        except (serial.SerialException, OSError, TypeError) as exc:
            raise LinkError(f"serial port {self.name}: write failed: {exc}") from None

    def read(self) -> bytes:
        """What has arrived, without waiting."""
        try:
            return bytes(self._port.read(_READ_SIZE))
        except (serial.SerialException, OSError, TypeError) as exc:
            raise LinkError(f"serial port {self.name}: read failed (unplugged?): {exc}") from None

    def close(self) -> None:
        """Close the port (idempotent)."""
        self._port.close()


def _open_problem(port: str, exc: serial.SerialException) -> str:
    code = exc.errno if isinstance(exc.errno, int) else None
    text = str(exc)
    if code in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EBUSY) or "exclusively lock" in text:
        return f"serial port {port} is busy: another program has it open (find it with: fuser {port})"
    if code == errno.EACCES:
        return f"serial port {port}: permission denied (add this user to the dialout group, log in again)"
    if "configure port" in text or code == errno.ENOTTY:
        return f"{port} is not a tty: it cannot be configured as a serial port"
    return f"serial port {port} cannot be opened: {text}"


class PtyLink(_Closing):
    """The master end of a pseudo-terminal; its slave device node behaves like a serial port."""

    def __init__(self, master: int, slave: int, path: str, *, write_timeout: float = 1.0) -> None:
        self._master = master
        self._slave = slave  # held open so the node stays usable while the other end reopens it
        self._path = path
        self._write_timeout = write_timeout
        self._closed = False

    @property
    def path(self) -> str:
        """The slave device path, to open with `SerialLink.open` (or any serial program)."""
        return self._path

    def fileno(self) -> int:
        """The master's file descriptor, for an event loop's reader (e.g. asyncio's add_reader)."""
        self._check_open()
        return self._master

    def write(self, data: bytes) -> None:
        """Send all of `data`; raises `LinkError` if the other end stops reading for `write_timeout` s."""
        self._check_open()
        view = memoryview(data)
        while view:
            try:
                view = view[os.write(self._master, view):]
            except BlockingIOError:
                _, writable, _ = select.select([], [self._master], [], self._write_timeout)
                if not writable:
                    raise LinkError(
                        f"pty {self._path}: the other end has not read for {self._write_timeout} s"
                    ) from None

    def read(self) -> bytes:
        """What has arrived, without waiting."""
        self._check_open()
        chunks = []
        while True:
            try:
                chunk = os.read(self._master, _READ_SIZE)
            except BlockingIOError:
                break
            if not chunk:
                break
            chunks.append(chunk)
        return b"".join(chunks)

    def close(self) -> None:
        """Close both ends of the pseudo-terminal (idempotent); the device node disappears."""
        if not self._closed:
            self._closed = True
            os.close(self._master)
            os.close(self._slave)

    def _check_open(self) -> None:
        if self._closed:
            raise LinkError(f"pty {self._path} is closed")


def pty_pair() -> tuple[PtyLink, str]:
    """A pseudo-terminal in raw mode: (a link on its master end, the slave device path)."""
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    path = os.ttyname(slave)
    return PtyLink(master, slave, path), path
