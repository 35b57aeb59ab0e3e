"""Closed loop through the Rust controller: determinism and the controller's effect."""

import numpy as np
import pytest

from slipctl.sim.closed_loop import run
from slipctl.sim.experiments import quasi_static_step_limit_m
from slipctl.sim.metrics import AXLE_NAMES, power_balance, run_metrics
from slipctl.sim.params import SensorParams
from slipctl.sim.terrain import FLAT, Obstacle

NOISY = dict(encoder_counts_per_rev=256, omega_noise_rad_s=0.02, angle_noise_rad=0.002)


def test_same_seed_same_run():
    ob = Obstacle.step(0.015)

    def go(seed: int):
        return run("proposed", ob, sensors=SensorParams(**NOISY, seed=seed), duration_s=2.0)

    a, b, c = go(3), go(3), go(4)
    for field in ("hub_xy_m", "tau_out_nm", "normal_n", "c"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert not np.array_equal(a.tau_out_nm, c.tau_out_nm)


def test_flat_ground_tracks_the_running_speed_without_slip():
    rec = run("standard", FLAT, duration_s=3.0)
    m = run_metrics(rec)
    speed = np.diff(rec.hub_xy_m[:, 1, 0]) / rec.world.control_period_s
    assert speed[-500:].mean() == pytest.approx(0.25, rel=0.01)
    assert abs(m.slip_ratio_avg) < 0.002


def test_proposed_slips_less_than_standard_on_a_short_climb():
    # 0.1 m over a 20° ramp: both climb; the standard PID on fixed kinematics
    # slips more on the front and rear wheels (measured 1.8 % vs 0.7 %).
    ob = Obstacle.ramp_angle(0.1, 20.0)
    std = run_metrics(run("standard", ob))
    prop = run_metrics(run("proposed", ob))
    assert std.success and prop.success
    assert prop.slip_ratio_avg < std.slip_ratio_avg
    total = lambda m: sum(w.slip_distance_m for w in m.wheels.values())  # noqa: E731
    assert total(prop) < total(std)


def test_step_above_the_quasi_static_bound_is_not_climbed():
    # The middle wheel carries 45 % of the weight; at μ = 0.4 a force balance
    # bounds its step at ≈ 22 mm. The simulation must not beat physics.
    bound = quasi_static_step_limit_m(0.4)["vehicle"]
    m = run_metrics(run("proposed", Obstacle.step(bound + 0.015)))
    assert not m.success


def test_dead_band_keeps_the_estimator_quiet_on_flat_ground():
    # Nothing slips on flat ground. The core's over-speed dead band (5 % of
    # |ω_ref|) keeps c at 1; the paper's strict comparison (proposed_strict)
    # flags 1e-3 rad/s differences and c chatters (measured mean 0.50).
    quiet = run_metrics(run("proposed", FLAT, duration_s=2.0))
    strict = run_metrics(run("proposed_strict", FLAT, duration_s=2.0))
    assert abs(quiet.slip_ratio_avg) < 1e-3 and abs(strict.slip_ratio_avg) < 1e-3
    assert quiet.mean_c > 0.999
    assert strict.mean_c < 0.8


def test_power_ratio_above_one_is_the_motor_reaction_on_a_pitching_body():
    # Literal slope, standard PID: the front wheel's power ratio reads above
    # 100 % (measured 100.5 %). The balance F_t·v = τ·ω_rel + τ·ω_body −
    # Δ(½Iω²) − slip loss must close, and the excess must be the body-pitch
    # term: against what the wheel itself receives (τ·ω_abs) no wheel
    # delivers more than it gets.
    rec = run("standard", Obstacle.ramp(0.1, 1.0))
    m = run_metrics(rec)
    assert m.wheels["front"].power_ratio > 1.0
    for i, name in enumerate(AXLE_NAMES):
        b = power_balance(rec, i)
        assert b.traction_j / b.motor_j == pytest.approx(m.wheels[name].power_ratio, rel=1e-9)
        assert abs(b.residual_j) < 1e-3 * b.motor_j
        assert b.slip_loss_j >= -1e-4 * b.motor_j  # friction only dissipates
        assert abs(b.wheel_kinetic_j) < 0.01 * b.motor_j
        assert b.traction_j <= b.motor_j + b.body_pitch_j
    front = power_balance(rec, 0)
    assert front.body_pitch_j > front.traction_j - front.motor_j > 0.0
