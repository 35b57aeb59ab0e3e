"""The board's command watchdog: hold, ramp, latch.

Without a valid command the board keeps the last torque for ``hold_ticks`` (a late host
frame must not jerk the motors), then ramps it linearly to zero, reaching zero at
``zero_ticks`` ticks after the last valid command, and latches COMM_LOST there.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class WatchdogOutput:
    torque_scale: float  # multiplies the last applied torque
    hold: bool
    ramp: bool
    expired: bool  # this tick reached zero_ticks: latch COMM_LOST


class CommandWatchdog:
    """Counts ticks since the last valid command and says how much torque is left."""

    def __init__(self, hold_ticks: int, zero_ticks: int) -> None:
        if not 0 <= hold_ticks < zero_ticks:
            raise ValueError(f"need 0 <= hold_ticks < zero_ticks, got {hold_ticks}, {zero_ticks}")
        self.hold_ticks = hold_ticks
        self.zero_ticks = zero_ticks
        # None: no command since boot or since expiry, so there is nothing to hold.
        self.age_ticks: int | None = None

    def reset(self) -> None:
        self.age_ticks = None

    def tick(self, fed: bool) -> WatchdogOutput:
        """Advance one tick; ``fed`` says a valid command was applied in this tick."""
        if fed:
            self.age_ticks = 0
            return WatchdogOutput(1.0, False, False, False)
        if self.age_ticks is None:
            return WatchdogOutput(0.0, False, False, False)
        self.age_ticks += 1
        age = self.age_ticks
        if age <= self.hold_ticks:
            return WatchdogOutput(1.0, True, False, False)
        if age < self.zero_ticks:
            scale = (self.zero_ticks - age) / (self.zero_ticks - self.hold_ticks)
            return WatchdogOutput(scale, False, True, False)
        self.age_ticks = None
        return WatchdogOutput(0.0, False, False, True)
