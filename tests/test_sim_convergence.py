"""The physics substeps and solver iterations are enough: results do not move when raised.

This is the check that chose ``WorldParams.substeps`` and ``solver_iterations``:
closed-loop runs on the 45° slope (contacts sliding, sticking and switching
friction, the hardest case here) at the defaults against 4× the substeps and
2× the iterations. Through the climb (the first 2 s) the trajectories agree
point by point. Once the vehicle stalls at the foot of the slope its wheels
spin and it slides back and forth: that motion is chaotic (a 1e-6 change
grows to centimetres), so there only the outcome and how high the middle
wheel got are compared.
"""

import numpy as np

from slipctl.sim.closed_loop import MIDDLE, run
from slipctl.sim.metrics import run_metrics
from slipctl.sim.params import WorldParams
from slipctl.sim.terrain import Obstacle

SLOPE = Obstacle.ramp_angle(0.1, 45.0)


def _fine(world: WorldParams) -> WorldParams:
    return world.with_changes(
        substeps=4 * world.substeps, solver_iterations=2 * world.solver_iterations
    )


def test_climb_phase_converged():
    runs = [
        run("standard", SLOPE, world=w, duration_s=2.0, stop_on_success=False)
        for w in (WorldParams(), _fine(WorldParams()))
    ]
    (a, b) = runs
    np.testing.assert_allclose(a.hub_xy_m[-1], b.hub_xy_m[-1], atol=0.001)  # 1 mm
    sa = np.array([w.slip_ratio for w in run_metrics(a).wheels.values()])
    sb = np.array([w.slip_ratio for w in run_metrics(b).wheels.values()])
    np.testing.assert_allclose(sa, sb, atol=0.005)
    np.testing.assert_allclose(a.normal_n.mean(axis=0), b.normal_n.mean(axis=0), rtol=0.01)


def test_outcome_converged():
    a = run("standard", SLOPE)
    b = run("standard", SLOPE, world=_fine(WorldParams()))
    assert a.success == b.success and a.stalled == b.stalled
    top_a = a.hub_xy_m[:, MIDDLE, 1].max()
    top_b = b.hub_xy_m[:, MIDDLE, 1].max()
    assert abs(top_a - top_b) < 0.005
