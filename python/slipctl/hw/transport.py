"""Bytes in and out of the serial port, nothing about frames.

Any pyserial URL works (``/dev/ttyUSB0``, a pty path, ``socket://127.0.0.1:PORT``,
``rfc2217://``…). Waiting uses ``select`` on the port's file descriptor so the timeout can
change every call without reconfiguring the port (pyserial's ``timeout`` setter re-applies
termios settings each time).
"""

from __future__ import annotations

import contextlib
import select

import serial

from slipctl.hw.timing import LinkTiming


class TransportError(OSError):
    """The port is missing, failed, or went away; the runner reconnects."""


class SerialTransport:
    """One serial port opened through ``serial.serial_for_url``."""

    def __init__(self, url: str, timing: LinkTiming) -> None:
        self.url = url
        self.timing = timing
        self._port: serial.SerialBase | None = None
        self._fd: int | None = None

    @property
    def is_open(self) -> bool:
        return self._port is not None

    def open(self) -> None:
        try:
            port = serial.serial_for_url(
                self.url,
                baudrate=self.timing.baud,
                timeout=0,  # non-blocking reads; waiting is done in select
                write_timeout=self.timing.write_timeout_s,
                do_not_open=True,
            )
            if hasattr(port, "exclusive") and self.url.startswith("/"):
                port.exclusive = True  # a second runner on the same boards is a hazard
            port.open()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f"cannot open {self.url}: {exc}") from exc
        try:
            fd = port.fileno()
        except (AttributeError, NotImplementedError, OSError, serial.SerialException):
            fd = None
        if fd is None:
            # Handlers without a descriptor (e.g. loop://) wait in pyserial's own read.
            port.timeout = self.timing.period_s
        self._port, self._fd = port, fd

    def close(self) -> None:
        port, self._port, self._fd = self._port, None, None
        if port is not None:
            with contextlib.suppress(Exception):
                port.close()

    def read(self, timeout_s: float) -> bytes:
        """Whatever has arrived, waiting up to ``timeout_s`` for the first byte."""
        port = self._port
        if port is None:
            raise TransportError(f"{self.url} is not open")
        try:
            if self._fd is not None:
                ready, _, _ = select.select([self._fd], [], [], max(timeout_s, 0.0))
                if not ready:
                    return b""
                # A hung-up tty or closed socket is readable but empty: pyserial raises then.
                return port.read(4096)
            first = port.read(1)
            if not first:
                return b""
            waiting = port.in_waiting
            return first + (port.read(waiting) if waiting else b"")
        except (serial.SerialException, OSError, ValueError) as exc:
            if isinstance(exc, TransportError):
                raise
            raise TransportError(f"{self.url}: {exc}") from exc

    def write(self, data: bytes) -> None:
        port = self._port
        if port is None:
            raise TransportError(f"{self.url} is not open")
        try:
            port.write(data)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f"{self.url}: write failed: {exc}") from exc
