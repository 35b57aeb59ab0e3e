"""Wall-clock speed of the simulator (``-m realtime``; depends on the machine's load)."""

import pytest

from slipctl.sim.closed_loop import run
from slipctl.sim.terrain import Obstacle


@pytest.mark.realtime
def test_default_run_at_least_ten_times_real_time():
    import time

    best = 0.0
    for _ in range(3):
        start = time.perf_counter()
        rec = run("proposed", Obstacle.ramp(0.1, 1.0))
        best = max(best, rec.time_s[-1] / (time.perf_counter() - start))
    assert best >= 10.0
