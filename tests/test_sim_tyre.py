"""The opt-in slip-dependent ("tyre") contact: its curve, its physics, its defaults."""

import json
import math

import numpy as np
import pytest

from slipctl.cli import main
from slipctl.sim.closed_loop import run
from slipctl.sim.metrics import run_metrics
from slipctl.sim.params import TyreParams, VehicleParams, WorldParams
from slipctl.sim.plant import VehiclePlant
from slipctl.sim.terrain import FLAT, Obstacle
from slipctl.sim.tyre import fit
from slipctl.sim.variants import make_controller
from slipctl.sim.vehicle import VehicleWorld

TYRE = WorldParams(contact_model="tyre")
R = VehicleParams().wheel_radius_m


def _wheel_torques(front_nm: float, middle_nm: float, rear_nm: float) -> np.ndarray:
    """Paper-order wheel torques giving these forward axle torques (3 and 7 mirrored)."""
    return np.array([front_nm / 2, 0.0, -front_nm / 2, middle_nm, rear_nm / 2, 0.0, -rear_nm / 2])


# -- the curve -----------------------------------------------------------------------------


def test_curve_peak_full_slip_and_odd_symmetry():
    c = fit(0.4, 0.3, TyreParams().slip_at_peak)
    sp = TyreParams().slip_at_peak
    assert sp == 0.03
    assert c.mu(0.0) == 0.0
    assert c.mu(sp) == pytest.approx(0.4, abs=1e-12)
    assert c.mu_and_slope(sp)[1] == pytest.approx(0.0, abs=1e-9)
    assert c.mu(1.0) == pytest.approx(0.3, abs=1e-12)
    # The peak is the maximum: a fine grid never exceeds it.
    grid = np.linspace(0.0, 1.0, 20001)
    values = np.array([c.mu(s) for s in grid])
    assert values.max() == pytest.approx(0.4, abs=1e-9)
    assert grid[values.argmax()] == pytest.approx(sp, abs=1e-4)
    for s in (0.001, 0.01, sp, 0.2, 0.7, 1.0, 1.5):
        assert c.mu(-s) == -c.mu(s)
    # Beyond full slip the curve holds μ(1); the slope is even and 0 there.
    assert c.mu(1.7) == c.mu(1.0)
    assert c.mu_and_slope(-0.01)[1] == c.mu_and_slope(0.01)[1]
    assert c.mu_and_slope(1.2)[1] == 0.0


def test_curve_hand_checked_values():
    # Coefficients for μ_peak 0.4 at 3 %, 0.3 at full slip: c1 0.40357, c2 226.03,
    # c3 0.10357. By hand: e^(−226.03·0.03) = 0.001135, so μ(0.03)/c1 = 1 − 0.001135
    # − 6.781·0.001135 = 0.99117 (c1 = 0.4/0.99117), c3 = c1·c2·0.001135 (peak),
    # μ(1) = c1 − c3 = 0.30000.
    c = fit(0.4, 0.3, 0.03)
    assert (c.c1, c.c2, c.c3) == pytest.approx((0.40357, 226.03, 0.10357), rel=1e-4)
    # μ(0.01) = c1·(1 − e^(−2.2603)) − c3·0.01 = 0.40357·0.89567 − 0.00104 = 0.36042
    assert c.mu(0.01) == pytest.approx(0.36042, abs=2e-5)
    # Small-slip stiffness c1·c2 − c3 = 91.11 per unit slip; μ = 0.1 needs 0.126 % slip.
    assert c.mu_and_slope(0.0)[1] == pytest.approx(91.11, abs=0.01)
    assert c.slip_for(0.1) == pytest.approx(0.001262, abs=1e-6)
    assert c.slip_for(-0.1) == -c.slip_for(0.1)


def test_fit_recovers_burckhardts_published_dry_asphalt_curve():
    # Burckhardt's dry asphalt: c1 1.2801, c2 23.99, c3 0.52. Its peak and full-slip
    # values fed back to the fit must give the same coefficients.
    c1, c2, c3 = 1.2801, 23.99, 0.52
    sp = math.log(c1 * c2 / c3) / c2
    peak = c1 * (1 - math.exp(-c2 * sp)) - c3 * sp
    slide = c1 * (1 - math.exp(-c2)) - c3
    c = fit(peak, slide, sp)
    assert (c.c1, c.c2, c.c3) == pytest.approx((c1, c2, c3), rel=1e-9)
    assert sp == pytest.approx(0.170, abs=0.001)


def test_curve_rejects_impossible_parameters():
    with pytest.raises(ValueError, match="slip at the peak"):
        fit(0.4, 0.3, 0.0)
    with pytest.raises(ValueError, match="μ_slide"):
        fit(0.3, 0.4, 0.03)
    with pytest.raises(ValueError, match="above the peak"):
        fit(0.4, 0.3, 0.03).slip_for(0.41)


# -- the defaults --------------------------------------------------------------------------


def test_default_contact_is_coulomb():
    assert WorldParams().contact_model == "coulomb"
    world = VehicleWorld(VehicleParams(), WorldParams(), FLAT)
    assert world.tyre_curve is None
    assert all(s.friction == 1.0 for a in world.axles for s in a.body.shapes)
    tyre = VehicleWorld(VehicleParams(), TYRE, FLAT)
    assert tyre.tyre_curve is not None
    assert all(s.friction == 0.0 for a in tyre.axles for s in a.body.shapes)
    with pytest.raises(ValueError, match="contact_model"):
        VehicleWorld(VehicleParams(), WorldParams(contact_model="rubber"), FLAT)


def test_cli_default_is_coulomb_and_json_records_the_model(tmp_path):
    out = {}
    for contact in (None, "tyre"):
        path = tmp_path / f"{contact}.json"
        args = ["sim", "--obstacle", "flat", "--duration", "0.3", "--json", str(path)]
        assert main(args + ([] if contact is None else ["--contact", contact])) == 0
        out[contact] = json.loads(path.read_text())
    assert out[None]["contact_model"] == "coulomb"
    assert out["tyre"]["contact_model"] == "tyre"
    summary = tmp_path / "compare.json"
    args = ["compare", "--out", str(tmp_path / "c"), "--json", str(summary), "--jobs", "1"]
    args += ["--quiet", "--no-gif", "--controllers", "standard", "--contact", "tyre"]
    assert main(args) == 0
    data = json.loads(summary.read_text())
    assert data["contact_model"] == "tyre"
    assert data["table_ii"]["slope30"]["standard"]["contact_model"] == "tyre"


# -- physics -------------------------------------------------------------------------------


def test_parked_on_flat_ground_stays_put():
    plant = VehiclePlant(FLAT, world=TYRE)
    start = np.array([plant.world.hub(a) for a in plant.world.axles])
    for _ in range(2000):
        plant.step(np.zeros(7), 0.001)
    end = np.array([plant.world.hub(a) for a in plant.world.axles])
    assert np.abs(end - start).max() < 1e-6
    assert np.abs(plant.truth.tangential_n).max() < 1e-3


def _parked_creep_m_s(world: WorldParams, slope_deg: float) -> float:
    """Middle-hub speed of a vehicle held at zero speed by the standard PID on a slope.

    The slope is flat ground with gravity tilted by ``slope_deg`` (nose uphill).
    The speed is measured from 1 s to 3 s, after the hold has caught the start.
    """
    plant = VehiclePlant(FLAT, world=world)
    th = math.radians(slope_deg)
    plant.world.space.gravity = (
        -world.gravity_m_s2 * math.sin(th),
        -world.gravity_m_s2 * math.cos(th),
    )
    ctl = make_controller("standard", VehicleParams(), world, None)
    s = plant.step(np.zeros(7), 0.001)
    xs = []
    for _ in range(3000):
        res = ctl.step(
            s.omega_rad_s,
            0.0,
            theta_a_rad=s.theta_a_rad,
            theta_b_rad=s.theta_b_rad,
            alpha_rad=s.alpha_rad,
        )
        s = plant.step(res.tau_out_nm, 0.001)
        xs.append(plant.world.middle.x)
    return (xs[-1] - xs[999]) / 2.0


def test_parked_on_the_literal_slope_creeps_at_the_slip_floor():
    # Held wheels on 5.7°: traction ratios 0.05–0.19, so a slip-based contact must
    # creep, at about v_eps·s (s ≈ 0.06–0.3 %, v_eps 10 mm/s: tens of µm/s).
    creep = _parked_creep_m_s(TYRE, 5.71)
    coulomb = _parked_creep_m_s(WorldParams(), 5.71)
    assert -5e-5 < creep < -5e-6  # measured −2.2e-5 m/s (77 mm per hour), downhill
    assert abs(coulomb) < 5e-6  # measured −2.8e-6 m/s: sticking contacts hold


@pytest.mark.parametrize("rear_ratio", [0.2, 0.35])
def test_steady_traction_settles_at_the_slip_the_curve_predicts(rear_ratio):
    # Rolling at ~0.19 m/s, the front axle drives and the rear brakes with equal
    # and opposite torques: the vehicle coasts at constant speed, each wheel in
    # torque balance F_t = τ/r. Its slip must be the curve's s(F_t/N). At steady
    # rolling the implicit step is exact (v, N constant), so what remains is the
    # slow relaxation of the start: measured agreement after 1.5 s is better than
    # 1e-6 relative (slips 0.15 %, −0.34 % at 0.2; 0.32 %, −1.5 % at 0.35, near the
    # 3 % peak's knee). Tolerance 0.1 % of the slip: loose against that, tight
    # against any error in the slip's definition or the force's scale.
    plant = VehiclePlant(FLAT, world=TYRE)
    curve = plant.world.tyre_curve
    assert curve is not None
    for _ in range(250):
        plant.step(_wheel_torques(0.6, 0.4, 0.3), 0.001)
    tau = rear_ratio * plant.truth.normal_n[2] * R
    for _ in range(1500):
        plant.step(_wheel_torques(tau, 0.0, -tau), 0.001)
    tr = plant.truth
    rim = R * np.asarray(tr.omega_abs_rad_s)
    v = np.asarray(tr.hub_speed_m_s)
    assert 0.15 < v[1] < 0.4
    slip = (rim - v) / np.maximum(np.abs(rim), np.abs(v))
    ft = np.asarray(tr.tangential_n)
    ratio = ft / np.asarray(tr.normal_n)
    assert ft[0] == pytest.approx(tau / R, rel=0.01)
    assert ft[2] == pytest.approx(-tau / R, rel=0.01)
    for axle in (0, 2):
        assert slip[axle] == pytest.approx(curve.slip_for(ratio[axle]), rel=1e-3)
    assert slip[0] > 0.0 > slip[2]


def test_spinning_wheel_transmits_the_sliding_value():
    # Stall torque against a wall far too tall to climb: the wheels spin
    # (slip → 1) and F_t/N → μ(1) = μ_d = 0.3.
    plant = VehiclePlant(Obstacle.step(0.5), world=TYRE)
    for _ in range(3000):
        plant.step(_wheel_torques(6.0, 3.0, 6.0), 0.001)
    tr = plant.truth
    ratio = np.asarray(tr.tangential_n) / np.asarray(tr.normal_n)
    assert ratio[1] == pytest.approx(0.3, abs=0.01)
    assert ratio[2] == pytest.approx(0.3, abs=0.01)


def test_deterministic():
    ob = Obstacle.ramp_angle(0.1, 30.0)
    a = run("proposed", ob, world=TYRE, duration_s=1.5, stop_on_success=False)
    b = run("proposed", ob, world=TYRE, duration_s=1.5, stop_on_success=False)
    np.testing.assert_array_equal(a.hub_xy_m, b.hub_xy_m)
    np.testing.assert_array_equal(a.tangential_n, b.tangential_n)
    np.testing.assert_array_equal(a.c, b.c)


# -- convergence (as tests/test_sim_convergence.py does for the Coulomb contact) ----------


def _fine(world: WorldParams) -> WorldParams:
    return world.with_changes(
        substeps=4 * world.substeps, solver_iterations=2 * world.solver_iterations
    )


@pytest.mark.parametrize("angle_deg", [45.0, 5.71])
def test_tyre_climb_converged(angle_deg):
    # One physics step per 1 ms tick against four (and twice the iterations),
    # through the first 2.5 s of a climb (the front and middle wheels on the
    # slope). Measured: end positions within 0.17 mm, slips within 0.06 points,
    # mean F_t within 0.12 N.
    ob = Obstacle.ramp_angle(0.1, angle_deg)
    a, b = (
        run("standard", ob, world=w, duration_s=2.5, stop_on_success=False)
        for w in (TYRE, _fine(TYRE))
    )
    np.testing.assert_allclose(a.hub_xy_m[-1], b.hub_xy_m[-1], atol=0.001)  # 1 mm
    sa = np.array([w.slip_ratio for w in run_metrics(a).wheels.values()])
    sb = np.array([w.slip_ratio for w in run_metrics(b).wheels.values()])
    np.testing.assert_allclose(sa, sb, atol=0.002)
    np.testing.assert_allclose(a.tangential_n.mean(axis=0), b.tangential_n.mean(axis=0), atol=0.2)


@pytest.mark.slow
def test_tyre_table_ii_outcome_converged():
    # Whole Table II runs (standard on 45° and the literal slope): outcome, time and
    # average slip do not move with 4× substeps and 2× iterations.
    for ob in (Obstacle.ramp_angle(0.1, 45.0), Obstacle.ramp(0.1, 1.0)):
        ma, mb = (run_metrics(run("standard", ob, world=w)) for w in (TYRE, _fine(TYRE)))
        assert ma.success == mb.success
        assert ma.climb_time_s == pytest.approx(mb.climb_time_s, abs=0.01)
        assert ma.slip_ratio_avg == pytest.approx(mb.slip_ratio_avg, abs=0.002)
