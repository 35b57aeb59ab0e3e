"""The board's end of the serial line: a pseudo-terminal or a loopback TCP socket.

Both can vanish and come back, as a USB-serial adapter does when its cable is pulled. The
pty is published under a stable symlink (like ``/dev/serial/by-id/…``) because each new pty
gets a new ``/dev/pts/N``; the host reopens the symlink.
"""

from __future__ import annotations

import contextlib
import errno
import os
import socket
import tty
from typing import Protocol


class BoardLink(Protocol):
    url: str

    def open(self) -> None: ...
    def close(self) -> None: ...
    def fileno(self) -> int | None: ...
    def read(self) -> bytes: ...
    def write(self, data: bytes) -> int: ...


class PtyLink:
    """A pty whose slave side the host opens through ``link_path``."""

    def __init__(self, link_path: str) -> None:
        self.link_path = link_path
        self.url = link_path
        self._master: int | None = None
        self._slave: int | None = None
        self.dropped_bytes = 0

    def open(self) -> None:
        master, slave = os.openpty()
        # Raw mode at once: until the host configures the port, the line discipline would
        # otherwise echo our own frames back to us and mangle 0x0a/0x0d bytes.
        tty.setraw(slave)
        # Keeping the slave open means the master never sees EIO while the host reconnects.
        os.set_blocking(master, False)
        self._master, self._slave = master, slave
        tmp = f"{self.link_path}.tmp{os.getpid()}"
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        os.symlink(os.ttyname(slave), tmp)
        os.replace(tmp, self.link_path)

    def close(self) -> None:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.link_path)
        for fd in (self._master, self._slave):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._master = self._slave = None

    def fileno(self) -> int | None:
        return self._master

    def read(self) -> bytes:
        if self._master is None:
            return b""
        try:
            return os.read(self._master, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:
                return b""
            raise

    def write(self, data: bytes) -> int:
        if self._master is None:
            self.dropped_bytes += len(data)
            return 0
        try:
            n = os.write(self._master, data)
        except BlockingIOError:
            n = 0  # the host is not reading: a UART would overrun too
        except OSError as exc:
            if exc.errno != errno.EIO:
                raise
            n = 0
        self.dropped_bytes += len(data) - n
        return n


class SocketLink:
    """A TCP server on 127.0.0.1 serving one host at a time (pyserial ``socket://``)."""

    def __init__(self, port: int = 0) -> None:
        self.port = port
        self.url = ""
        self._listener: socket.socket | None = None
        self._conn: socket.socket | None = None
        self.dropped_bytes = 0

    def open(self) -> None:
        listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        listener.bind(("127.0.0.1", self.port))
        listener.listen(1)
        listener.setblocking(False)
        self.port = listener.getsockname()[1]  # keep the same port across vanish/return
        self.url = f"socket://127.0.0.1:{self.port}"
        self._listener = listener

    def close(self) -> None:
        for s in (self._conn, self._listener):
            if s is not None:
                with contextlib.suppress(OSError):
                    s.close()
        self._conn = self._listener = None

    def fileno(self) -> int | None:
        if self._conn is not None:
            return self._conn.fileno()
        return self._listener.fileno() if self._listener is not None else None

    def _accept(self) -> None:
        if self._conn is None and self._listener is not None:
            try:
                conn, _ = self._listener.accept()
            except BlockingIOError:
                return
            conn.setblocking(False)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._conn = conn

    def read(self) -> bytes:
        self._accept()
        if self._conn is None:
            return b""
        try:
            data = self._conn.recv(4096)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:  # the host went away: wait for the next one
            with contextlib.suppress(OSError):
                self._conn.close()
            self._conn = None
        return data

    def write(self, data: bytes) -> int:
        self._accept()
        if self._conn is None:
            self.dropped_bytes += len(data)
            return 0
        try:
            n = self._conn.send(data)
        except BlockingIOError:
            n = 0
        except OSError:
            n = 0
            with contextlib.suppress(OSError):
                self._conn.close()
            self._conn = None
        self.dropped_bytes += len(data) - n
        return n
