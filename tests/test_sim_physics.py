"""Physics sanity of the pymunk vehicle, open loop (no controller involved)."""

import math

import numpy as np
import pytest

from slipctl.sim.motor import limited_torque_nm
from slipctl.sim.params import MotorParams, SensorParams, VehicleParams, WorldParams
from slipctl.sim.plant import VehiclePlant
from slipctl.sim.terrain import FLAT, Obstacle

G = 9.81


def _wheel_torques(front_nm: float, middle_nm: float, rear_nm: float) -> np.ndarray:
    """Paper-order wheel torques giving these forward axle torques (3 and 7 mirrored)."""
    return np.array([front_nm / 2, 0.0, -front_nm / 2, middle_nm, rear_nm / 2, 0.0, -rear_nm / 2])


def test_parked_vehicle_stays_put_and_loads_match_statics():
    plant = VehiclePlant(FLAT)
    start = [plant.world.hub(a) for a in plant.world.axles]
    for _ in range(2000):
        plant.step(np.zeros(7), 0.001)
    end = [plant.world.hub(a) for a in plant.world.axles]
    for (x0, y0), (x1, y1) in zip(start, end, strict=True):
        assert abs(x1 - x0) < 1e-4 and abs(y1 - y0) < 1e-4
    p = VehicleParams()
    # Front body's centre of gravity is on the front hub; the rear body's is
    # 105 mm behind the middle hub on a 400 mm link.
    rear_chassis = p.rear_body_mass_kg - 3 * p.wheel_mass_kg
    rear_n = (rear_chassis * p.rear_cog_behind_middle_m / p.rear_link_m + 2 * p.wheel_mass_kg) * G
    expected = np.array(
        [p.front_body_mass_kg * G, p.total_mass_kg * G - p.front_body_mass_kg * G - rear_n, rear_n]
    )
    np.testing.assert_allclose(np.asarray(plant.truth.normal_n), expected, rtol=0.01)
    assert np.asarray(plant.truth.tangential_n) == pytest.approx([0, 0, 0], abs=0.05)


def test_low_torque_on_flat_ground_rolls_without_slip():
    plant = VehiclePlant(FLAT)
    slips = []
    for k in range(1500):
        plant.step(_wheel_torques(0.3, 0.3, 0.3), 0.001)
        tr = plant.truth
        if k > 200:
            rim = 0.066 * np.asarray(tr.omega_abs_rad_s)
            slips.append((rim - np.asarray(tr.hub_speed_m_s)) / rim)
    assert np.asarray(plant.truth.hub_speed_m_s)[1] > 0.1  # it does move
    assert np.max(np.abs(slips)) < 0.01


def _friction_demand_run(world: WorldParams) -> np.ndarray:
    """Torques that ask every wheel for F_t = 0.35·N at rest loads; max slip speed per axle."""
    vehicle = VehicleParams(motor=MotorParams(no_load_speed_rad_s=1e6, stall_torque_nm=100.0))
    plant = VehiclePlant(FLAT, vehicle=vehicle, world=world)
    n = np.asarray(plant.truth.normal_n)
    ratio = 0.35
    accel = ratio * G  # total traction 0.35·W on the whole mass W/g
    r = vehicle.wheel_radius_m
    moment = vehicle.wheel_inertia_kg_m2 + vehicle.motor.reflected_inertia_kg_m2
    wheels = np.array([2, 1, 2])
    axle_tau = ratio * n * r + wheels * moment * accel / r
    worst = np.zeros(3)
    for _ in range(100):
        plant.step(_wheel_torques(*axle_tau), 0.001)
        tr = plant.truth
        worst = np.maximum(
            worst, np.abs(r * np.asarray(tr.omega_abs_rad_s) - np.asarray(tr.hub_speed_m_s))
        )
    return worst


def test_static_friction_holds_what_dynamic_friction_would_not():
    # 0.35 lies between μ_d = 0.3 and μ_s = 0.4: with the switch the middle
    # contact (which carries F_t/N ≈ 0.35 throughout) sticks; with static =
    # dynamic = 0.3 the same torques make it slide. Accelerating moves load from
    # the front to the rear wheel, so the front slides and the rear sticks
    # either way; only the rear's sticking is checked besides.
    stick = _friction_demand_run(WorldParams())
    slide = _friction_demand_run(WorldParams(mu_static=0.3, mu_dynamic=0.3))
    assert np.all(stick[1:] < WorldParams().stick_slip_threshold_m_s)
    assert slide[1] > 0.02


def test_a_spinning_wheel_transmits_dynamic_friction():
    # Stall torque on every wheel of a vehicle held by a 1 m wall of a step
    # far taller than it can climb: the wheels spin and F_t/N → μ_d.
    plant = VehiclePlant(Obstacle.step(0.5))
    for _ in range(3000):
        plant.step(_wheel_torques(6.0, 3.0, 6.0), 0.001)
    tr = plant.truth
    slipping = (0.066 * np.asarray(tr.omega_abs_rad_s) - np.asarray(tr.hub_speed_m_s)) > 0.05
    assert slipping[1] and slipping[2]
    ratio = np.asarray(tr.tangential_n) / np.asarray(tr.normal_n)
    assert ratio[1] == pytest.approx(0.3, abs=0.01)
    assert ratio[2] == pytest.approx(0.3, abs=0.01)


def test_motor_speed_torque_line():
    m = MotorParams()
    assert limited_torque_nm(10.0, 0.0, m) == m.stall_torque_nm
    assert limited_torque_nm(10.0, m.no_load_speed_rad_s / 2, m) == pytest.approx(
        m.stall_torque_nm / 2
    )
    assert limited_torque_nm(10.0, m.no_load_speed_rad_s, m) == pytest.approx(0.0)
    assert limited_torque_nm(-10.0, m.no_load_speed_rad_s / 2, m) == -m.stall_torque_nm
    assert limited_torque_nm(-10.0, -m.no_load_speed_rad_s / 2, m) == pytest.approx(
        -m.stall_torque_nm / 2
    )
    assert limited_torque_nm(0.5, 3.0, m) == 0.5


def test_mirrored_wheels_report_negative_speeds_and_lateral_wheels_zero():
    plant = VehiclePlant(FLAT)
    for _ in range(500):
        s = plant.step(_wheel_torques(0.4, 0.2, 0.4), 0.001)
    w = s.omega_rad_s
    assert w[0] > 0.5 and w[3] > 0.5 and w[4] > 0.5
    assert w[2] == -w[0] and w[6] == -w[4]
    assert w[1] == 0.0 and w[5] == 0.0
    # Lateral wheels' torque goes nowhere: the same run with it gives the same state.
    other = VehiclePlant(FLAT)
    tau = _wheel_torques(0.4, 0.2, 0.4)
    tau[1] = tau[5] = 2.0
    for _ in range(500):
        s2 = other.step(tau, 0.001)
    np.testing.assert_array_equal(s2.omega_rad_s, w)


def test_same_seed_same_noisy_sensors():
    sensors = SensorParams(
        encoder_counts_per_rev=512, omega_noise_rad_s=0.05, angle_noise_rad=0.002, seed=7
    )

    def trace(seed: int) -> np.ndarray:
        sp = SensorParams(**{**sensors.__dict__, "seed": seed})
        plant = VehiclePlant(Obstacle.ramp(0.05, 0.2), sensors=sp)
        rows = []
        for _ in range(800):
            s = plant.step(_wheel_torques(0.8, 0.4, 0.8), 0.001)
            rows.append([*s.omega_rad_s, s.theta_a_rad, s.theta_b_rad, s.alpha_rad])
        return np.array(rows)

    a, b, c = trace(7), trace(7), trace(8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_encoder_speed_is_unbiased():
    plant = VehiclePlant(FLAT, sensors=SensorParams(encoder_counts_per_rev=64))
    meas, true = [], []
    for _ in range(1500):
        s = plant.step(_wheel_torques(0.3, 0.3, 0.3), 0.001)
        meas.append(s.omega_rad_s[3])
        true.append(np.asarray(plant.truth.omega_rel_rad_s)[1])
    quantum = 2 * math.pi / (64 * VehicleParams().motor.gear_ratio) / 0.001
    assert np.all(np.abs(np.round(np.array(meas) / quantum) * quantum - meas) < 1e-9)
    assert np.mean(meas[500:]) == pytest.approx(np.mean(true[500:]), rel=0.02)


def test_eq2_angles_from_potentiometer_and_tilt_meter():
    ramp = Obstacle.ramp_angle(0.1, 30.0)
    plant = VehiclePlant(ramp, sensors=SensorParams(eq2_source="joint_tilt"))
    w = plant.world
    # Drive until the front wheel is halfway up the ramp face, the others on the floor.
    while w.front.y < 0.066 + 0.05:
        s = plant.step(_wheel_torques(1.0, 0.5, 1.0), 0.001)
        assert w.time_s < 3.0
    assert w.middle.y < 0.067
    assert s.theta_b_rad == pytest.approx(w.tilt_rad + w.pitch_joint_rad)
    assert s.theta_a_rad == pytest.approx(-w.pitch_joint_rad)
    assert s.alpha_rad == pytest.approx(w.tilt_rad)
    # The contact source sees the slope under the front wheel; the tilt meter does not.
    assert abs(plant.truth.config.alpha_rad - math.radians(30.0)) < 0.02
    assert abs(s.alpha_rad) < 0.05
    with pytest.raises(ValueError, match="eq2_source"):
        VehiclePlant(FLAT, sensors=SensorParams(eq2_source="guess"))
