//! The estimator on hand-worked cases (docs/control-law.md, eq. 3–7).
//!
//! Layout in every case: wheels 1, 3, 4, 5, 7 drive along x (3 and 7
//! mirror-mounted, so forward is negative for them), 2 and 6 are lateral and
//! inactive. Reference speed v = 4 rad/s.

use slipctl_core::slip::{estimate, estimate_fixed, SlipParams};
use slipctl_core::{SlipError, Status};

const V: f32 = 4.0;
const FWD: [f32; 7] = [V, 0.0, -V, V, V, 0.0, -V];
/// Drive direction of each wheel when going forward (0 for the inactive ones).
const DIR: [f32; 7] = [1.0, 0.0, -1.0, 1.0, 1.0, 0.0, -1.0];
const PARAMS: SlipParams = SlipParams {
    active_min_rad_s: 1e-3,
    c_floor: 0.0,
    overspeed_deadband: 0.0,
};

struct Result7 {
    active: [bool; 7],
    slipping: [bool; 7],
    c_i: [f32; 7],
    c: f32,
    status: Status,
}

fn run(omega_ref: [f32; 7], omega: [f32; 7], tau: [f32; 7]) -> Result7 {
    let mut r = Result7 {
        active: [false; 7],
        slipping: [false; 7],
        c_i: [0.0; 7],
        c: 0.0,
        status: Status::empty(),
    };
    let s = estimate(
        &omega_ref,
        &omega,
        &tau,
        &PARAMS,
        &mut r.active,
        &mut r.slipping,
        &mut r.c_i,
    )
    .unwrap();
    r.c = s.c;
    r.status = s.status;
    r
}

/// ω = ref + d·over-speed, τ = d·drive torque, per wheel.
fn wheels(over_speed: [f32; 7], drive: [f32; 7], forward: bool) -> ([f32; 7], [f32; 7], [f32; 7]) {
    let s = if forward { 1.0 } else { -1.0 };
    let r: [f32; 7] = core::array::from_fn(|i| s * FWD[i]);
    let w = core::array::from_fn(|i| r[i] + s * DIR[i] * over_speed[i]);
    let t = core::array::from_fn(|i| s * DIR[i] * drive[i]);
    (r, w, t)
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-6
}

#[test]
fn one_wheel_slipping() {
    // Wheel 4 over-speeds by 2 rad/s and carries 0.5 N·m; the others are on
    // their references with 1 N·m. n_a = 5.
    // wheel 4: ō = (2−2)/4 = 0 < 2 ✓;  m̄ = (4.5−0.5)/4 = 1.0 > 0.5 ✓  → c4 = 0.5
    // others:  ō = (2−0)/4 = 0.5 > 0  → condition 1 fails            → c = 1
    let (r, w, t) = wheels(
        [0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 1.0, 0.5, 1.0, 0.0, 1.0],
        true,
    );
    let out = run(r, w, t);
    assert_eq!(out.active, [true, false, true, true, true, false, true]);
    assert_eq!(
        out.slipping,
        [false, false, false, true, false, false, false]
    );
    assert!(close(out.c_i[3], 0.5));
    assert!(close(out.c, 0.5));
    assert!(out.status.contains(Status::SLIP_DETECTED));
}

#[test]
fn two_wheels_slipping_smallest_c_wins() {
    // Wheels 1 and 5 over-speed by 1, carry 0.6 and 0.8 N·m; the rest 1 N·m.
    // Σo = 2, Σm = 0.6 + 0.8 + 3 = 4.4.
    // wheel 1: ō = 0.25 ✓, m̄ = 3.8/4 = 0.95 ✓ → c1 = 0.6/0.95 = 0.631 579
    // wheel 5: ō = 0.25 ✓, m̄ = 3.6/4 = 0.90 ✓ → c5 = 0.8/0.90 = 0.888 889
    let (r, w, t) = wheels(
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [0.6, 0.0, 1.0, 1.0, 0.8, 0.0, 1.0],
        true,
    );
    let out = run(r, w, t);
    assert_eq!(
        out.slipping,
        [true, false, false, false, true, false, false]
    );
    assert!(close(out.c_i[0], 0.631_579), "{}", out.c_i[0]);
    assert!(close(out.c_i[4], 0.888_889), "{}", out.c_i[4]);
    assert!(close(out.c, 0.631_579));
}

#[test]
fn stuck_wheel_does_not_make_the_others_slip() {
    // The paper's misjudgement case: wheel 4 is stuck (ω = 0, o4 = −4), so every
    // other wheel looks fast: ō = −1 < 0, condition 1 holds for all four. With
    // equal torques condition 2 fails for every one of them: nothing slips.
    let (r, w, t) = wheels(
        [0.0, 0.0, 0.0, -V, 0.0, 0.0, 0.0],
        [1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        true,
    );
    let out = run(r, w, t);
    assert_eq!(out.slipping, [false; 7]);
    assert_eq!(out.c, 1.0);
}

#[test]
fn stuck_wheel_pushing_hard_is_indistinguishable_from_slip_of_the_others() {
    // A limit of the comparison, documented in docs/control-law.md: if the stuck
    // wheel's PID winds up to 3 N·m, the free wheels look both faster (ō = −1)
    // and lighter (m̄ = (3+3)/4 = 1.5 > 1): all four are flagged, c = 1/1.5.
    let (r, w, t) = wheels(
        [0.0, 0.0, 0.0, -V, 0.0, 0.0, 0.0],
        [1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0],
        true,
    );
    let out = run(r, w, t);
    assert_eq!(out.slipping, [true, false, true, false, true, false, true]);
    assert!(close(out.c, 2.0 / 3.0));
}

#[test]
fn reverse_driving_gives_the_same_answer() {
    let (r, w, t) = wheels(
        [0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 1.0, 0.5, 1.0, 0.0, 1.0],
        false,
    );
    assert!(r[0] < 0.0 && r[2] > 0.0);
    let out = run(r, w, t);
    assert_eq!(
        out.slipping,
        [false, false, false, true, false, false, false]
    );
    assert!(close(out.c, 0.5));
}

#[test]
fn mirror_mounted_wheel_slipping() {
    // Wheel 3 turns negative when driving forward. It slips at ω = −6 (ref −4)
    // with τ = −0.5: o3 = −1·(−6+4) = 2, m3 = 0.5 → c3 = 0.5/1 = 0.5.
    let mut omega = FWD;
    omega[2] = -6.0;
    let tau = [1.0, 0.0, -0.5, 1.0, 1.0, 0.0, -1.0];
    let out = run(FWD, omega, tau);
    assert_eq!(
        out.slipping,
        [false, false, true, false, false, false, false]
    );
    assert!(close(out.c, 0.5));
}

#[test]
fn fewer_than_two_active_wheels() {
    let out = run(
        [V, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_eq!(out.c, 1.0);
    assert!(out.status.contains(Status::TOO_FEW_ACTIVE));
    assert_eq!(out.active.iter().filter(|a| **a).count(), 1);
}

#[test]
fn all_torques_zero() {
    let (r, w, _) = wheels([0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0], [0.0; 7], true);
    let out = run(r, w, [0.0; 7]);
    assert_eq!(out.slipping, [false; 7]);
    assert_eq!(out.c, 1.0);
}

#[test]
fn nonpositive_mean_of_others_leaves_c_at_one() {
    // Wheel 4 brakes (m = −0.5) while the others carry nothing: both conditions
    // hold but m̄ = 0, so c4 cannot be formed.
    let (r, w, t) = wheels(
        [0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -0.5, 0.0, 0.0, 0.0],
        true,
    );
    let out = run(r, w, t);
    assert!(out.slipping[3]);
    assert_eq!(out.c, 1.0);
    assert!(out.status.contains(Status::NONPOSITIVE_MEAN));
}

#[test]
fn c_floor_bounds_c() {
    let (r, w, t) = wheels(
        [0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 1.0, 0.1, 1.0, 0.0, 1.0],
        true,
    );
    let mut active = [false; 7];
    let mut slipping = [false; 7];
    let mut c_i = [0.0; 7];
    let params = SlipParams {
        active_min_rad_s: 1e-3,
        c_floor: 0.3,
        overspeed_deadband: 0.0,
    };
    let s = estimate(&r, &w, &t, &params, &mut active, &mut slipping, &mut c_i).unwrap();
    assert_eq!(s.c, 0.3);
}

#[test]
fn bad_slices_are_refused_naming_the_argument() {
    let mut a = [false; 3];
    let mut s = [false; 3];
    let mut c = [0.0; 3];
    let err = estimate(
        &[1.0; 3], &[1.0; 2], &[0.0; 3], &PARAMS, &mut a, &mut s, &mut c,
    );
    assert_eq!(
        err,
        Err(SlipError::LengthMismatch {
            field: "omega",
            len: 2,
            expected: 3
        })
    );
    let err = estimate(
        &[1.0; 3],
        &[1.0, f32::NAN, 1.0],
        &[0.0; 3],
        &PARAMS,
        &mut a,
        &mut s,
        &mut c,
    );
    assert_eq!(
        err,
        Err(SlipError::NonFinite {
            field: "omega",
            index: 1
        })
    );
}

#[test]
fn deadband_ignores_small_overspeed() {
    // Dead band 0.05 at |ω_ref| = 4 rad/s is 0.2 rad/s. Wheel 4 ahead of the
    // others' mean (0) by 0.1 → not flagged; by 0.3 → flagged, c4 = 0.5.
    let params = SlipParams {
        overspeed_deadband: 0.05,
        ..PARAMS
    };
    for (over, expect) in [(0.1, false), (0.3, true)] {
        let (r, w, t) = wheels(
            [0.0, 0.0, 0.0, over, 0.0, 0.0, 0.0],
            [1.0, 0.0, 1.0, 0.5, 1.0, 0.0, 1.0],
            true,
        );
        let mut a = [false; 7];
        let mut s = [false; 7];
        let mut c = [0.0; 7];
        let sum = estimate(&r, &w, &t, &params, &mut a, &mut s, &mut c).unwrap();
        assert_eq!(s[3], expect, "over-speed {over}");
        assert_eq!(sum.c, if expect { 0.5 } else { 1.0 });
    }
}

#[test]
fn default_deadband_stops_the_flat_ground_chatter() {
    // One tick of the simulated vehicle on flat ground (docs/simulator.md), where
    // nothing slips: speed errors of 3e-4..7e-4 rad/s, and the redundant PIDs
    // pulling against each other (front +0.118, middle −0.173 N·m). The strict
    // comparison flags the middle wheel with m4 < 0, so c4 hits the floor and
    // every torque goes to 0 for that tick; the default dead band does not.
    let r = [3.788, 0.0, -3.788, 3.788, 3.788, 0.0, -3.788];
    let err = [-7e-4, 0.0, 7e-4, 3e-4, 3e-4, 0.0, -3e-4];
    let w: [f32; 7] = core::array::from_fn(|i| r[i] + err[i]);
    let t = [0.118, 0.0, -0.118, -0.173, -0.031, 0.0, 0.031];
    let strict = estimate_fixed(&r, &w, &t, &PARAMS);
    assert!(strict.slipping[3]);
    assert_eq!(strict.summary.c, 0.0);
    let default = estimate_fixed(&r, &w, &t, &slipctl_core::ControllerConfig::paper().slip);
    assert_eq!(default.slipping, [false; 7]);
    assert_eq!(default.summary.c, 1.0);
}
