"""The slip-dependent ("tyre") contact curve μ(s).

Burckhardt's form (M. Burckhardt, Fahrwerktechnik: Radschlupf-Regelsysteme,
Vogel, 1993; used e.g. by Kiencke & Nielsen, Automotive Control Systems, 2005):

    μ(s) = c1·(1 − e^(−c2·s)) − c3·s,    0 ≤ s ≤ 1,

extended as an odd function (μ(−s) = −μ(s): braking mirrors driving) and held
at μ(±1) beyond full slip. The three coefficients are fitted to three
conditions: μ'(s_p) = 0 and μ(s_p) = μ_peak at the slip of the peak s_p, and
μ(1) = μ_slide. With μ_peak = Table I's static 0.4 and μ_slide = its dynamic
0.3 the curve is the slip-dependent counterpart of the Coulomb contact: the
same largest traction ratio and the same sliding value, but every bit of
traction costs slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache


@dataclass(frozen=True)
class TyreCurve:
    """μ(s) with its fitted Burckhardt coefficients."""

    c1: float
    c2: float
    c3: float
    slip_at_peak: float
    mu_peak: float

    def mu(self, slip: float) -> float:
        """Traction ratio F_t/N at longitudinal slip ``slip`` (odd, saturated at |s| = 1)."""
        s = min(abs(slip), 1.0)
        value = self.c1 * (1.0 - math.exp(-self.c2 * s)) - self.c3 * s
        return value if slip >= 0.0 else -value

    def mu_and_slope(self, slip: float) -> tuple[float, float]:
        """μ(s) and dμ/ds (0 beyond full slip)."""
        s = abs(slip)
        if s >= 1.0:
            value = self.c1 * (1.0 - math.exp(-self.c2)) - self.c3
            return (value if slip >= 0.0 else -value), 0.0
        e = math.exp(-self.c2 * s)
        value = self.c1 * (1.0 - e) - self.c3 * s
        slope = self.c1 * self.c2 * e - self.c3  # even in s
        return (value if slip >= 0.0 else -value), slope

    def slip_for(self, ratio: float) -> float:
        """The slip (on the rising branch) at which μ(s) = ``ratio``, |ratio| ≤ μ_peak."""
        target = abs(ratio)
        if target > self.mu_peak:
            raise ValueError(f"traction ratio {ratio} above the peak {self.mu_peak}")
        lo, hi = 0.0, self.slip_at_peak
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if self.mu(mid) < target:
                lo = mid
            else:
                hi = mid
        s = 0.5 * (lo + hi)
        return s if ratio >= 0.0 else -s


@lru_cache(maxsize=64)
def fit(mu_peak: float, mu_slide: float, slip_at_peak: float) -> TyreCurve:
    """The Burckhardt coefficients through the peak (μ_peak at s_p) and μ_slide at s = 1.

    With c3 = c1·c2·e^(−c2·s_p) (the peak condition), the ratio of the two value
    conditions depends on c2 alone; it is solved by bisection.
    """
    if not 0.0 < slip_at_peak < 1.0:
        raise ValueError(f"slip at the peak must lie in (0, 1), not {slip_at_peak}")
    if not 0.0 < mu_slide <= mu_peak:
        raise ValueError(f"need 0 < μ_slide ≤ μ_peak, not {mu_slide}, {mu_peak}")
    sp = slip_at_peak

    def peak_shape(c2: float) -> float:  # μ(s_p)/c1
        e = math.exp(-c2 * sp)
        return 1.0 - e - c2 * sp * e

    def slide_shape(c2: float) -> float:  # μ(1)/c1
        return 1.0 - math.exp(-c2) - c2 * math.exp(-c2 * sp)

    def residual(c2: float) -> float:
        return mu_slide * peak_shape(c2) - mu_peak * slide_shape(c2)

    # residual → μ_slide − μ_peak·(1 − c2·e^(−c2·s_p)) … < 0 as c2 grows large
    # and > 0 near c2 = 1/s_p (the shapes' ratio crosses μ_slide/μ_peak once).
    lo, hi = 1.0 / sp, 1.0 / sp
    while residual(hi) > 0.0:
        hi *= 2.0
    while residual(lo) < 0.0:
        lo *= 0.5
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if residual(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    c2 = 0.5 * (lo + hi)
    c1 = mu_peak / peak_shape(c2)
    c3 = c1 * c2 * math.exp(-c2 * sp)
    return TyreCurve(c1=c1, c2=c2, c3=c3, slip_at_peak=sp, mu_peak=mu_peak)
