"""The simulated boards' motor-and-wheel model."""

from __future__ import annotations

import numpy as np
import pytest

from firmware_sim import WheelParams, WheelPlant
from firmware_sim.params import FORWARD_SIGN

FORWARD_TAU = 1.5 * FORWARD_SIGN


def run(plant: WheelPlant, tau: np.ndarray, seconds: float) -> None:
    for _ in range(round(seconds / 1e-3)):
        sensors = plant.step(tau, 1e-3)
    return sensors


def test_rest_with_zero_torque_stays_exactly_at_rest():
    plant = WheelPlant()
    s = run(plant, np.zeros(7), 0.2)
    assert np.all(s.omega_rad_s == 0.0) and plant.body_speed_m_s == 0.0


def test_forward_torque_drives_the_body_with_little_slip():
    plant = WheelPlant()
    s = run(plant, FORWARD_TAU, 0.5)
    r = plant.params.wheel_radius_m
    assert plant.body_speed_m_s > 0.1
    rim = FORWARD_SIGN * s.omega_rad_s * r
    x_wheels = FORWARD_SIGN != 0
    # every x wheel rolls forward at close to the body speed
    assert np.all(rim[x_wheels] > 0)
    assert np.all(np.abs(rim[x_wheels] - plant.body_speed_m_s) < 0.05)
    # the lateral wheels are held by their contact
    assert np.all(np.abs(s.omega_rad_s[~x_wheels]) < 1e-9)


def test_a_wheel_without_grip_spins_up_faster_than_the_others():
    plant = WheelPlant()
    plant.set_grip(3, 0.0)  # the middle wheel on ice
    s = run(plant, 0.3 * FORWARD_SIGN, 0.1)
    forward = FORWARD_SIGN * s.omega_rad_s
    # alone it only has its own inertia to spin; the others carry a share of the body
    assert forward[3] > 2 * max(forward[[0, 2, 4, 6]])
    s = run(plant, 0.3 * FORWARD_SIGN, 2.0)
    assert s.omega_rad_s[3] <= plant.params.motor_no_load_speed_rad_s


def test_speed_torque_line_limits_motoring_not_braking():
    plant = WheelPlant()
    plant.omega_rad_s[:] = 0.5 * plant.params.motor_no_load_speed_rad_s
    stall = plant.params.motor_stall_torque_nm
    limited = plant.motor_torque_limit_nm(np.full(7, stall))
    assert limited == pytest.approx(np.full(7, 0.5 * stall))
    braking = plant.motor_torque_limit_nm(np.full(7, -stall))
    assert braking == pytest.approx(np.full(7, -stall))


def test_incline_reported_as_alpha():
    plant = WheelPlant(WheelParams(incline_rad=0.1))
    assert plant.reset().alpha_rad == 0.1


def test_bad_inputs_raise_clear_errors_or_give_zero_torque():
    plant = WheelPlant()
    with pytest.raises(ValueError, match="tau_cmd_nm"):
        plant.step(np.zeros(6), 1e-3)
    with pytest.raises(ValueError, match="dt_s"):
        plant.step(np.zeros(7), float("nan"))
    with pytest.raises(ValueError, match="wheel_index"):
        plant.set_grip(7, 0.5)
    s = plant.step(np.full(7, np.nan), 1e-3)
    assert np.all(s.tau_nm == 0.0)
