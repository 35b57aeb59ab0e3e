"""The motor-board firmware logic, free of I/O and wall-clock time.

One ``tick`` is one 1 ms control period of the real boards: apply the newest valid command
received since the last tick, run the watchdog, step the plant, return the state frame.
Whatever drives the ticks (real time or lockstep) and whatever carries the bytes (pty,
socket, fault injector) lives in ``firmware_sim.server``.
"""

from __future__ import annotations

from array import array
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from firmware_sim.params import NUM_WHEELS, BoardParams
from firmware_sim.watchdog import CommandWatchdog
from slipctl import proto
from slipctl.plant import Plant, Sensors

_U16 = 0x10000


def _saturate(values: object, limit: float) -> tuple[list[float], bool]:
    """Clip to the wire range; non-finite readings become 0. Says whether anything changed."""
    arr = np.asarray(values, dtype=float)
    finite = np.isfinite(arr)
    clipped = np.clip(np.where(finite, arr, 0.0), -limit, limit)
    changed = bool(not finite.all() or np.any(np.abs(arr[finite]) > limit))
    return [float(v) for v in clipped], changed


@dataclass(frozen=True)
class AppliedCommand:
    """One command the board applied, as it decoded it: the evidence for corruption checks."""

    tick: int
    seq: int
    flags: int
    tau_nm: tuple[float, ...]


class AppliedLog:
    """Applied commands in flat arrays: thousands of small objects would make the garbage
    collector stall the 1 ms clock. Iterating yields ``AppliedCommand``."""

    def __init__(self) -> None:
        self._tick = array("Q")
        self._seq = array("H")
        self._flags = array("B")
        self._tau = array("d")

    def append(self, tick: int, seq: int, flags: int, tau_nm: list[float]) -> None:
        self._tick.append(tick)
        self._seq.append(seq)
        self._flags.append(flags)
        self._tau.extend(tau_nm)

    def __len__(self) -> int:
        return len(self._seq)

    def __getitem__(self, i: int) -> AppliedCommand:
        if not -len(self) <= i < len(self):
            raise IndexError(i)
        i %= len(self)
        tau = tuple(self._tau[i * NUM_WHEELS : (i + 1) * NUM_WHEELS])
        return AppliedCommand(self._tick[i], self._seq[i], self._flags[i], tau)

    def __iter__(self) -> Iterator[AppliedCommand]:
        for i in range(len(self)):
            yield self[i]


@dataclass
class BoardStats:
    ticks: int = 0
    valid_commands: int = 0
    applied_commands: int = 0
    stale_commands: int = 0
    crc_errors: int = 0
    framing_errors: int = 0
    seq_gaps: int = 0
    comm_lost_latches: int = 0
    resets: int = 0
    clamped_ticks: int = 0
    missed_command_ticks: int = 0  # armed, and no new valid command arrived for this tick
    # Board time from the last valid command to the COMM_LOST latch, worst case.
    max_ms_to_comm_lost: float = 0.0
    ms_to_comm_lost: list[float] = field(default_factory=list)


class Board:
    """State of the seven motor drivers' firmware as the host sees it through the protocol."""

    def __init__(self, plant: Plant, params: BoardParams | None = None) -> None:
        self.params = params if params is not None else BoardParams()
        self.plant = plant
        self.decoder = proto.Decoder()
        self.stats = BoardStats()
        self.applied = AppliedLog()
        self.watchdog = CommandWatchdog(
            self.params.watchdog_hold_ticks, self.params.watchdog_zero_ticks
        )
        self.sensors: Sensors = plant.reset()
        self._boot()

    def _boot(self) -> None:
        self.seq = 0
        self.time_ticks = 0
        self.armed = False
        self.comm_lost = False
        self.just_reset = True
        self.enable_run = 0
        self.rx_seq = proto.SeqTracker()
        self.held_tau_nm = np.zeros(NUM_WHEELS)
        self.clamped = False
        self.last_applied: proto.CommandFrame | None = None
        self.last_applied_digest = 0
        self.last_valid_tick: int | None = None
        # Last valid command received at all (even if superseded): what the hardware-safety
        # fixture checks for ENABLE off.
        self.last_valid_command: proto.CommandFrame | None = None
        self._pending: proto.CommandFrame | None = None
        self.watchdog.reset()
        self.decoder.reset()
        self._crc_seen = 0
        self._framing_seen = 0

    def reset(self) -> None:
        """A reboot: RAM is lost (sequence, arming, latch); the wheels keep turning."""
        self.stats.resets += 1
        self._boot()

    # ----------------------------------------------------------------------------- receive
    def receive_bytes(self, data: bytes) -> None:
        """Feed link bytes; valid commands are queued for the next tick."""
        for frame in self.decoder.feed(data):
            if isinstance(frame, proto.CommandFrame):
                self._receive_command(frame)
            else:
                # A state frame on the command line is a wiring or echo fault, not a command.
                self.stats.framing_errors += 1
        crc = self.decoder.crc_errors - self._crc_seen
        framing = self.decoder.framing_errors - self._framing_seen
        if crc or framing:
            self._crc_seen = self.decoder.crc_errors
            self._framing_seen = self.decoder.framing_errors
            self.stats.crc_errors += crc
            self.stats.framing_errors += framing
            # A damaged frame breaks the run of good commands that arming requires.
            self.enable_run = 0

    def _receive_command(self, frame: proto.CommandFrame) -> None:
        self.stats.valid_commands += 1
        self.last_valid_command = frame
        kind, n = self.rx_seq.observe(frame.seq)
        if kind == "stale":
            self.stats.stale_commands += 1  # duplicate or reordered: never applied
            return
        if kind == "gap":
            self.stats.seq_gaps += n
        # Arming needs ARM_RUN valid ENABLE commands in sequence while nothing is latched.
        if frame.flags & proto.CMD_CLEAR_FAULT:
            self.comm_lost = False
            self.just_reset = False
            self.enable_run = 0  # the fresh run starts after the clearing command
        elif not frame.flags & proto.CMD_ENABLE or self.comm_lost or self.just_reset:
            self.enable_run = 0
        elif kind == "next":
            self.enable_run += 1
        else:
            self.enable_run = 1
        self._pending = frame  # newest wins: older ones of the same tick are superseded

    # -------------------------------------------------------------------------------- tick
    def tick(self) -> proto.StateFrame:
        """One 1 ms period: apply, watchdog, plant, state frame."""
        p = self.params
        self.time_ticks += 1
        self.stats.ticks += 1
        cmd, self._pending = self._pending, None
        if cmd is None and self.armed:
            self.stats.missed_command_ticks += 1
        if cmd is not None:
            self._apply(cmd)
        wd = self.watchdog.tick(fed=cmd is not None)
        if wd.ramp:
            self.enable_run = 0  # a link that needed the ramp is not a fresh run of commands
        if wd.expired:
            if not self.comm_lost:
                self.stats.comm_lost_latches += 1
                since_ms = (self.time_ticks - (self.last_valid_tick or 0)) * p.tick_s * 1e3
                self.stats.ms_to_comm_lost.append(since_ms)
                self.stats.max_ms_to_comm_lost = max(self.stats.max_ms_to_comm_lost, since_ms)
            self.comm_lost = True
            self.armed = False
            self.enable_run = 0
        tau_out = self.held_tau_nm * wd.torque_scale if self.armed else np.zeros(NUM_WHEELS)
        if self.clamped and self.armed:
            self.stats.clamped_ticks += 1
        self.sensors = self.plant.step(tau_out, p.tick_s)
        frame = self._state_frame(wd.hold, wd.ramp)
        self.seq = (self.seq + 1) % _U16
        return frame

    def _apply(self, cmd: proto.CommandFrame) -> None:
        p = self.params
        self.stats.applied_commands += 1
        self.last_applied = cmd
        self.last_applied_digest = proto.command_digest(cmd)
        self.last_valid_tick = self.time_ticks
        self.applied.append(self.time_ticks, cmd.seq, cmd.flags, list(cmd.tau_nm))
        if not cmd.flags & proto.CMD_ENABLE or self.comm_lost or self.just_reset:
            self.armed = False
        elif self.enable_run >= p.arm_min_valid_cmds:
            self.armed = True
        tau = np.asarray(cmd.tau_nm, dtype=float)
        tau = np.where(np.isfinite(tau), tau, 0.0)
        self.clamped = bool(np.any(np.abs(tau) > p.torque_limit_nm))
        self.held_tau_nm = np.clip(tau, -p.torque_limit_nm, p.torque_limit_nm)

    def _state_frame(self, hold: bool, ramp: bool) -> proto.StateFrame:
        s = self.sensors
        status = 0
        if self.armed:
            status |= proto.STATUS_ARMED
        if self.comm_lost:
            status |= proto.STATUS_COMM_LOST
        if hold:
            status |= proto.STATUS_WATCHDOG_HOLD
        if ramp:
            status |= proto.STATUS_WATCHDOG_RAMP
        if self.clamped:
            status |= proto.STATUS_TORQUE_CLAMPED
        if self.just_reset:
            status |= proto.STATUS_JUST_RESET
        last = self.last_applied
        omega, sat_w = _saturate(s.omega_rad_s, proto.OMEGA_MAX_RAD_S)
        tau, sat_t = _saturate(s.tau_nm, proto.TAU_MAX_NM)
        angles, sat_a = _saturate(
            [s.theta_a_rad, s.theta_b_rad, s.alpha_rad, s.tilt_roll_rad], proto.ANGLE_MAX_RAD
        )
        # Out-of-range measurements go out saturated and flagged: the host must not use them.
        faults = proto.FAULT_MEAS_RANGE if (sat_w or sat_t or sat_a) else 0
        return proto.StateFrame(
            seq=self.seq,
            cmd_seq_echo=last.seq if last is not None else 0,
            cmd_digest_echo=self.last_applied_digest,
            board_time_us=(self.time_ticks * round(self.params.tick_s * 1e6)) % (1 << 32),
            status=status,
            faults=faults,
            omega_rad_s=omega,
            tau_nm=tau,
            theta_a_rad=angles[0],
            theta_b_rad=angles[1],
            tilt_pitch_rad=angles[2],
            tilt_roll_rad=angles[3],
            rx_crc_errors=self.stats.crc_errors % _U16,
            rx_seq_gaps=self.rx_seq.gaps,
        )

    def encode_state(self, frame: proto.StateFrame) -> bytes:
        return proto.encode_state(frame)
