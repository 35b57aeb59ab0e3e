"""The USB-serial adapter latency timer check.

FTDI-style adapters hold received bytes up to ``latency_timer`` ms (16 by default) before
sending them over USB: at 1 kHz that alone misses every deadline. Linux exposes it at
``/sys/bus/usb-serial/devices/<tty>/latency_timer``.
"""

from __future__ import annotations

import os

SYSFS_USB_SERIAL = "/sys/bus/usb-serial/devices"


def latency_timer_ms(port: str, sysfs_root: str = SYSFS_USB_SERIAL) -> int | None:
    """The adapter's latency timer in ms, or None when the port is not a USB-serial tty."""
    if "://" in port:
        return None
    tty = os.path.basename(os.path.realpath(port))
    path = os.path.join(sysfs_root, tty, "latency_timer")
    try:
        with open(path) as fh:
            return int(fh.read().strip())
    except (OSError, ValueError):
        return None


def latency_warning(port: str, sysfs_root: str = SYSFS_USB_SERIAL) -> str | None:
    """A warning to print when the latency timer is not 1 ms, else None."""
    value = latency_timer_ms(port, sysfs_root)
    if value is None or value == 1:
        return None
    tty = os.path.basename(os.path.realpath(port))
    return (
        f"warning: {port} is a USB-serial adapter with latency_timer={value} ms; at 1 kHz it must "
        f"be 1 ms: echo 1 | sudo tee {os.path.join(sysfs_root, tty, 'latency_timer')}"
    )
