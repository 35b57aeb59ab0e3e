"""Choosing the one set of PID gains every controller shares.

Criterion (flat ground, standard controller only, never an obstacle): a
0.25 m/s speed step from rest; the response is the middle hub's horizontal
speed. Among the grid, keep the gains whose overshoot is at most
``MAX_OVERSHOOT`` and pick the fastest 2 % settling time; ties go to the
smaller gains. The worst wheel's mean slip ratio over the whole step is
reported beside (1.1–1.4 % on the whole grid, from the start-up load transfer,
so it cannot tell gains apart and is not part of the criterion).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from itertools import product

import numpy as np

from slipctl.sim.closed_loop import MIDDLE, RUNNING_SPEED_M_S, run
from slipctl.sim.metrics import wheel_metrics

MAX_OVERSHOOT = 0.05
SETTLING_BAND = 0.02
STEP_DURATION_S = 3.0
KP_GRID = (0.25, 0.5, 1.0, 2.0, 4.0)
KI_GRID = (2.5, 5.0, 10.0, 20.0, 40.0)


@dataclass(frozen=True)
class StepResponse:
    kp: float
    ki: float
    kd: float
    overshoot: float
    settling_s: float
    flat_slip: float

    @property
    def admissible(self) -> bool:
        return self.overshoot <= MAX_OVERSHOOT


def step_response(kp: float, ki: float, kd: float = 0.0) -> StepResponse:
    """The standard controller's 0.25 m/s step on flat ground."""
    rec = run("standard", gains={"kp": kp, "ki": ki, "kd": kd}, duration_s=STEP_DURATION_S)
    dt = rec.world.control_period_s
    pos = rec.hub_xy_m[:, MIDDLE, 0]
    speed = np.gradient(pos, dt)
    target = RUNNING_SPEED_M_S
    outside = np.flatnonzero(np.abs(speed - target) > SETTLING_BAND * target)
    settling = float(rec.time_s[outside[-1]]) if outside.size else 0.0
    if outside.size and outside[-1] == len(speed) - 1:
        settling = float("inf")
    everything = np.ones(rec.ticks, dtype=bool)
    slip = max(abs(wheel_metrics(rec, axle, everything).slip_ratio) for axle in range(3))
    return StepResponse(kp, ki, kd, float(speed.max() / target - 1.0), settling, slip)


def grid() -> list[StepResponse]:
    return [step_response(kp, ki) for kp, ki in product(KP_GRID, KI_GRID)]


def choose(responses: list[StepResponse]) -> StepResponse:
    ok = [r for r in responses if r.admissible]
    if not ok:
        raise RuntimeError("no gains on the grid meet the criterion")
    return min(ok, key=lambda r: (r.settling_s, r.kp, r.ki))


def as_rows(responses: list[StepResponse]) -> list[dict[str, float]]:
    return [asdict(r) for r in responses]
