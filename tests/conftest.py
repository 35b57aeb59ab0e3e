"""Shared fixtures. The firmware part: simulated boards that must end every test disarmed."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

try:
    from firmware_sim import Board  # noqa: F401  (installed: `pip install -e firmware_sim`)
except ImportError:  # not installed (the repo's firmware_sim/ looked like a namespace package)
    sys.modules.pop("firmware_sim", None)
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "firmware_sim"))


@pytest.fixture
def boards(tmp_path):
    """Factory for simulated boards on a pty (or socket); whatever the test does, teardown
    asserts that the last valid command each board received had CMD_ENABLE off."""
    from firmware_sim import Board, FirmwareServer, PtyLink, SocketLink, WheelPlant
    from slipctl import proto

    servers: list[FirmwareServer] = []
    # A real-time board thread must get the interpreter lock within its 1 ms tick.
    switch_interval_s = sys.getswitchinterval()
    sys.setswitchinterval(2e-4)

    def make(lockstep=True, faults=None, plant=None, socket=False, params=None, record=False):
        link = SocketLink(0) if socket else PtyLink(str(tmp_path / f"board{len(servers)}"))
        board = Board(plant if plant is not None else WheelPlant(), params)
        server = FirmwareServer(board, link, faults, lockstep=lockstep, record_states=record)
        servers.append(server)
        return server.start()

    yield make
    sys.setswitchinterval(switch_interval_s)
    for server in servers:
        server.stop()
    for server in servers:
        last = server.board.last_valid_command
        assert last is None or not last.flags & proto.CMD_ENABLE, "motors left enabled"
        assert server.error is None, f"firmware thread failed: {server.error!r}"
