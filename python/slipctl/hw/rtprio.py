"""Real-time scheduling for the control loop.

Under load the default Linux scheduler can preempt the loop for a full time slice (about a
millisecond): the whole budget of a 1 kHz loop. SCHED_FIFO puts the loop ahead of every
normal process; the loop sleeps in select between frames, so it does not starve them.
"""

from __future__ import annotations

import os


def set_realtime_priority(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` (1..99) for the calling thread; a warning if refused."""
    if not 1 <= priority <= 99:
        raise ValueError(f"rt priority must be in 1..99, got {priority}")
    if not hasattr(os, "sched_setscheduler"):
        return "warning: this platform has no SCHED_FIFO; running at normal priority"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        return (
            "warning: SCHED_FIFO refused (needs root or CAP_SYS_NICE / an rtprio limit); "
            "running at normal priority"
        )
    return None
