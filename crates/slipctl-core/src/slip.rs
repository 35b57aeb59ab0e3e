//! Slip estimation and torque coordination, eq. (3)–(7), in the reading of the
//! project's `docs/control-law.md`.
//!
//! A slipping wheel spins faster than its reference compared with the others
//! (condition 1) and, since it cannot pass its traction to the ground, carries
//! less drive torque than the others (condition 2). Seen in each wheel's own
//! drive direction d_i = sign(ω_ref,i):
//!
//! - over-speed o_i = d_i·(ω_i − ω_ref,i), drive torque m_i = d_i·τ_i;
//! - over the *active* wheels A (|ω_ref,i| ≥ `active_min_rad_s`), the means of
//!   the others ō_i, m̄_i (the paper's "/6" is n_a − 1 for seven wheels);
//! - slipping ⇔ o_i > ō_i (eq. 4) and m_i < m̄_i (eq. 5);
//! - c_i = m_i / m̄_i when slipping and m̄_i > 0, else 1, kept in [c_floor, 1] (eq. 6);
//! - c = min c_i, and every wheel's torque is scaled by the same c (eq. 7).
//!
//! Works on slices so that any number of wheels can be compared; the controller
//! calls it with its fixed-size arrays.

use crate::error::SlipError;
use crate::status::Status;

/// The estimator's two parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipParams {
    /// A wheel takes part only when |ω_ref| ≥ this [rad/s]: a wheel that is not
    /// asked to turn (a lateral wheel in pure x motion) has no drive direction.
    pub active_min_rad_s: f32,
    /// Lower bound of every c_i, in [0, 1]. 0 follows the paper (no floor).
    pub c_floor: f32,
}

/// What one estimation found, beside the per-wheel slices it filled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlipSummary {
    /// c = min c_i, in [c_floor, 1].
    pub c: f32,
    /// Number of active wheels n_a.
    pub active_count: usize,
    /// `TOO_FEW_ACTIVE`, `SLIP_DETECTED`, `NONPOSITIVE_MEAN` as they apply.
    pub status: Status,
}

/// Estimates slip from references `omega_ref` and measurements `omega` [rad/s] and
/// the PID tractions `tau` [N·m], writing per wheel whether it is active, whether
/// it slips and its c_i.
///
/// Every slice must have `omega_ref.len()` elements and every input must be
/// finite; otherwise nothing is written and an error names the argument.
pub fn estimate(
    omega_ref: &[f32],
    omega: &[f32],
    tau: &[f32],
    params: &SlipParams,
    active: &mut [bool],
    slipping: &mut [bool],
    c_i: &mut [f32],
) -> Result<SlipSummary, SlipError> {
    let n = omega_ref.len();
    let lens: [(&'static str, usize); 5] = [
        ("omega", omega.len()),
        ("tau", tau.len()),
        ("active", active.len()),
        ("slipping", slipping.len()),
        ("c_i", c_i.len()),
    ];
    for (field, len) in lens {
        if len != n {
            return Err(SlipError::LengthMismatch {
                field,
                len,
                expected: n,
            });
        }
    }
    for (field, values) in [("omega_ref", omega_ref), ("omega", omega), ("tau", tau)] {
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(SlipError::NonFinite { field, index });
        }
    }
    Ok(estimate_trusted(
        omega_ref, omega, tau, params, active, slipping, c_i,
    ))
}

/// [`estimate`] without the argument checks, for callers whose slices have equal
/// lengths and finite values by construction (the controller: its inputs were
/// checked and its torques are limited). Unequal lengths are not unsafe — the
/// extra elements are ignored — only meaningless.
#[cfg_attr(feature = "no-panic", no_panic::no_panic)]
pub fn estimate_trusted(
    omega_ref: &[f32],
    omega: &[f32],
    tau: &[f32],
    params: &SlipParams,
    active: &mut [bool],
    slipping: &mut [bool],
    c_i: &mut [f32],
) -> SlipSummary {
    // Pass 1: active set and the sums of over-speed and drive torque over it.
    let mut sum_o = 0.0f32;
    let mut sum_m = 0.0f32;
    let mut n_a = 0usize;
    for (((&r, &w), &t), a) in omega_ref.iter().zip(omega).zip(tau).zip(active.iter_mut()) {
        *a = libm::fabsf(r) >= params.active_min_rad_s && r != 0.0;
        if *a {
            let d = libm::copysignf(1.0, r);
            sum_o += d * (w - r);
            sum_m += d * t;
            n_a += 1;
        }
    }

    let mut status = Status::empty();
    slipping.fill(false);
    c_i.fill(1.0);
    if n_a < 2 {
        status.insert(Status::TOO_FEW_ACTIVE);
        return SlipSummary {
            c: 1.0,
            active_count: n_a,
            status,
        };
    }

    // Pass 2: compare each active wheel with the mean of the others.
    let inv_others = 1.0 / (n_a - 1) as f32;
    let mut c = 1.0f32;
    let wheels = omega_ref.iter().zip(omega).zip(tau).zip(active.iter());
    for ((((&r, &w), &t), &a), (s, ci)) in wheels.zip(slipping.iter_mut().zip(c_i.iter_mut())) {
        if !a {
            continue;
        }
        let d = libm::copysignf(1.0, r);
        let o = d * (w - r);
        let m = d * t;
        let o_bar = (sum_o - o) * inv_others;
        let m_bar = (sum_m - m) * inv_others;
        *s = o > o_bar && m < m_bar;
        if *s {
            status.insert(Status::SLIP_DETECTED);
            if m_bar > 0.0 {
                // max/min rather than clamp: no panic path.
                *ci = (m / m_bar).max(params.c_floor).min(1.0);
            } else {
                status.insert(Status::NONPOSITIVE_MEAN);
            }
        }
        c = c.min(*ci);
    }
    SlipSummary {
        c,
        active_count: n_a,
        status,
    }
}
