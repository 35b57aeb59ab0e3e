"""θa, θb, α from the side view, and the rolling-constraint factors they imply."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from slipctl.sim.configuration import configuration

angle = st.floats(min_value=-0.6, max_value=0.6)


def _hub_speed_ratio(link_angle: float, gamma_ref: float, gamma_other: float) -> float:
    """Speed of a hub moving along gamma_other, rigidly linked (at link_angle) to a hub
    moving at unit speed along gamma_ref: solve v_ref·u + ω·L·n = v·d for v."""
    u = np.array([math.cos(gamma_ref), math.sin(gamma_ref)])
    d = np.array([math.cos(gamma_other), math.sin(gamma_other)])
    n = np.array([-math.sin(link_angle), math.cos(link_angle)])
    # Unknowns (ω·L, v): ω·L·n − v·d = −u.
    sol = np.linalg.solve(np.column_stack([n, -d]), -u)
    return float(sol[1])


@given(angle, angle, angle, angle, angle)
def test_factors_are_the_rolling_constraint(phi_f, phi_r, g_m, g_f, g_r):
    middle = (0.0, 0.0)
    front = (0.195 * math.cos(phi_f), 0.195 * math.sin(phi_f))
    rear = (-0.4 * math.cos(phi_r), -0.4 * math.sin(phi_r))
    cfg = configuration(middle, front, rear, g_m, g_f, g_r)
    assert math.isclose(cfg.front_factor, _hub_speed_ratio(phi_f, g_m, g_f), rel_tol=1e-9)
    assert math.isclose(cfg.rear_factor, _hub_speed_ratio(phi_r, g_m, g_r), rel_tol=1e-9)
    # Eq. (2)'s printed front factor, evaluated at the angles handed to the controller.
    tb, al = cfg.theta_b_rad, cfg.alpha_rad
    assert math.isclose(math.cos(tb) / math.cos(al - tb), cfg.front_factor, rel_tol=1e-9)
    assert math.isclose(cfg.theta_a_rad + cfg.theta_b_rad, phi_r - g_m, abs_tol=1e-12)


def test_flat_and_undeformed_is_one_everywhere():
    cfg = configuration((0, 0.066), (0.195, 0.066), (-0.4, 0.066), 0.0, 0.0, 0.0)
    assert cfg.theta_a_rad == cfg.theta_b_rad == cfg.alpha_rad == 0.0
    assert cfg.front_factor == cfg.rear_factor == cfg.printed_rear_factor == 1.0


def test_printed_rear_factor_differs_with_the_front_on_a_slope():
    # Front wheel on a 45° ramp, middle and rear on the floor, rear link level.
    a = math.radians(45)
    cfg = configuration((0, 0.066), (0.195, 0.066), (-0.4, 0.066), 0.0, a, 0.0)
    assert math.isclose(cfg.rear_factor, 1.0)
    assert math.isclose(cfg.printed_rear_factor, math.cos(a))
    assert math.isclose(cfg.front_factor, 1 / math.cos(a))
