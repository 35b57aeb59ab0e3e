//! The per-wheel velocity PID that produces each wheel's control traction τ_i.
//!
//! Control engineering, in short:
//! - **Derivative on the measurement**, not on the error: a reference step (the
//!   Jacobian changes references abruptly when the body folds over a step) would
//!   otherwise give a derivative kick. The derivative is low-pass filtered with
//!   time constant `d_filter_s` because a differentiated encoder speed is noise.
//! - **Anti-windup against the torque limit** by conditional integration: while
//!   the output is saturated and the error pushes further into saturation, the
//!   integrator holds. The integral term itself is also kept within ±limit.
//! - **Anti-windup against the slip coordination** (optional, the
//!   `integrator_sees_c` choice): the coordinator scales every torque by c ≤ 1
//!   after the PID. An integrator that is not told keeps integrating the speed
//!   error that the scaling causes and wins much of the torque back. Told, it
//!   back-calculates toward the applied torque with time constant
//!   `tracking_time_s` — which lowers the total torque and can stall a climb.
//!   Both behaviours are real; the simulator compares them.
//!
//! The integral is stored as its torque contribution [N·m], so a gain change never
//! makes the output jump.

/// Gains and limits of one velocity PID. Units are those of the wheel shaft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain [N·m/(rad/s)].
    pub kp: f32,
    /// Integral gain [N·m/rad] (N·m per rad/s of error per second).
    pub ki: f32,
    /// Derivative gain [N·m·s/rad] (N·m per rad/s² of measured acceleration).
    pub kd: f32,
    /// Time constant of the derivative's first-order filter [s]; 0 = unfiltered.
    pub d_filter_s: f32,
    /// Output limit |τ| ≤ `tau_limit_nm` [N·m].
    pub tau_limit_nm: f32,
    /// Back-calculation time constant for the c scaling [s] (used only when the
    /// integrator is told of c); must be ≥ the control period.
    pub tracking_time_s: f32,
}

/// Coefficients precomputed from [`PidGains`] and the period, so the step does
/// multiplications only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidCoefficients {
    kp: f32,
    ki_dt: f32,
    /// Filter pole: D_k = d_pole·D_{k−1} − d_gain·(y_k − y_{k−1}).
    d_pole: f32,
    d_gain: f32,
    limit: f32,
    /// dt / tracking_time_s, in (0, 1].
    track: f32,
}

impl PidCoefficients {
    /// Discretises `gains` for `period_s` (backward Euler for the derivative
    /// filter, forward Euler for the integrator). Inputs are validated by the
    /// configuration builder.
    pub fn new(gains: &PidGains, period_s: f32) -> Self {
        let denom = gains.d_filter_s + period_s;
        PidCoefficients {
            kp: gains.kp,
            ki_dt: gains.ki * period_s,
            d_pole: gains.d_filter_s / denom,
            d_gain: gains.kd / denom,
            limit: gains.tau_limit_nm,
            track: period_s / gains.tracking_time_s,
        }
    }
}

/// One step's contributions, for telemetry: `output_nm` = clamp(P + I + D).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PidTerms {
    /// Proportional term [N·m].
    pub p_nm: f32,
    /// Integral term [N·m].
    pub i_nm: f32,
    /// Derivative term [N·m].
    pub d_nm: f32,
    /// The limited output τ [N·m].
    pub output_nm: f32,
    /// Whether the sum exceeded the limit.
    pub saturated: bool,
}

/// `v` held within ±`bound`. Unlike `f32::clamp` it has no panic path (clamp
/// asserts min ≤ max), and plain comparisons are cheaper than NaN-aware
/// `max`/`min`: the step's values are finite by construction.
fn limit(v: f32, bound: f32) -> f32 {
    if v > bound {
        bound
    } else if v < -bound {
        -bound
    } else {
        v
    }
}

/// The state of one wheel's PID.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pid {
    integral_nm: f32,
    derivative_nm: f32,
    last_measurement: f32,
    primed: bool,
}

impl Pid {
    /// A PID at rest.
    pub const fn new() -> Self {
        Pid {
            integral_nm: 0.0,
            derivative_nm: 0.0,
            last_measurement: 0.0,
            primed: false,
        }
    }

    /// Forgets the integral, the filter and the last measurement.
    pub fn reset(&mut self) {
        *self = Pid::new();
    }

    /// The integral term [N·m].
    pub fn integral_nm(&self) -> f32 {
        self.integral_nm
    }

    /// One control period: reference and measurement in rad/s.
    #[cfg_attr(feature = "no-panic", no_panic::no_panic)]
    pub fn update(
        &mut self,
        k: &PidCoefficients,
        reference_rad_s: f32,
        measured_rad_s: f32,
    ) -> PidTerms {
        let error = reference_rad_s - measured_rad_s;
        let p = k.kp * error;
        // The first sample has no predecessor: no derivative, rather than a kick
        // from an assumed zero speed.
        if self.primed {
            self.derivative_nm =
                k.d_pole * self.derivative_nm - k.d_gain * (measured_rad_s - self.last_measurement);
        }
        self.last_measurement = measured_rad_s;
        self.primed = true;
        let d = self.derivative_nm;

        let candidate = self.integral_nm + k.ki_dt * error;
        let unsat = p + candidate + d;
        let winding_up = (unsat).abs() > k.limit && (unsat > 0.0) == (error > 0.0);
        if !winding_up {
            self.integral_nm = candidate;
        }
        self.integral_nm = limit(self.integral_nm, k.limit);

        let sum = p + self.integral_nm + d;
        let output = limit(sum, k.limit);
        PidTerms {
            p_nm: p,
            i_nm: self.integral_nm,
            d_nm: d,
            output_nm: output,
            saturated: (sum).abs() > k.limit,
        }
    }

    /// Back-calculation toward the torque actually applied after coordination:
    /// I += (dt/T_t)·(applied − commanded).
    pub fn track_applied(&mut self, k: &PidCoefficients, commanded_nm: f32, applied_nm: f32) {
        self.integral_nm = limit(
            self.integral_nm + k.track * (applied_nm - commanded_nm),
            k.limit,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> PidGains {
        PidGains {
            kp: 0.5,
            ki: 10.0,
            kd: 0.0,
            d_filter_s: 0.0,
            tau_limit_nm: 2.0,
            tracking_time_s: 0.001,
        }
    }

    #[test]
    fn step_response_terms_by_hand() {
        // e = 1 rad/s, kp = 0.5, ki·dt = 10·0.001 = 0.01:
        // step 1: P = 0.5, I = 0.01, out = 0.51; step 2: I = 0.02, out = 0.52.
        let k = PidCoefficients::new(&gains(), 0.001);
        let mut pid = Pid::new();
        let t1 = pid.update(&k, 1.0, 0.0);
        assert_eq!(t1.p_nm, 0.5);
        assert!((t1.i_nm - 0.01).abs() < 1e-7);
        assert!((t1.output_nm - 0.51).abs() < 1e-6);
        let t2 = pid.update(&k, 1.0, 0.0);
        assert!((t2.i_nm - 0.02).abs() < 1e-7);
        assert!((t2.output_nm - 0.52).abs() < 1e-6);
    }

    #[test]
    fn integrator_holds_while_saturated() {
        // e = 10 rad/s: P = 5 N·m > 2 N·m limit from the first step, so the
        // integrator must never move.
        let k = PidCoefficients::new(&gains(), 0.001);
        let mut pid = Pid::new();
        for _ in 0..10_000 {
            let t = pid.update(&k, 10.0, 0.0);
            assert_eq!(t.output_nm, 2.0);
            assert!(t.saturated);
        }
        assert_eq!(pid.integral_nm(), 0.0);
        // And it recovers at once when the error reverses: no wound-up integral to unwind.
        let t = pid.update(&k, 0.0, 1.0);
        assert!(t.output_nm < 0.0);
    }

    #[test]
    fn windup_without_clamp_would_have_been_large() {
        // Small P, large error: the integral is the one that saturates; it stops at
        // the limit instead of growing to ki·e·t = 10·1·10 = 100 N·m.
        let g = PidGains { kp: 0.0, ..gains() };
        let k = PidCoefficients::new(&g, 0.001);
        let mut pid = Pid::new();
        for _ in 0..10_000 {
            pid.update(&k, 1.0, 0.0);
        }
        assert!(pid.integral_nm() <= 2.0 + 1e-6);
        assert!(pid.integral_nm() >= 1.99);
    }

    #[test]
    fn derivative_on_measurement_has_no_kick_on_reference_step() {
        let g = PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.01,
            d_filter_s: 0.0,
            ..gains()
        };
        let k = PidCoefficients::new(&g, 0.001);
        let mut pid = Pid::new();
        pid.update(&k, 0.0, 0.0);
        // Reference jumps, measurement does not: D stays 0.
        assert_eq!(pid.update(&k, 5.0, 0.0).d_nm, 0.0);
        // Measurement rises 0.1 rad/s in 1 ms: D = −kd·Δy/dt = −0.01·0.1/0.001 = −1.0.
        let d = pid.update(&k, 5.0, 0.1).d_nm;
        assert!((d + 1.0).abs() < 1e-4, "{d}");
    }

    #[test]
    fn derivative_filter_first_order() {
        // Tf = 9 ms, dt = 1 ms: pole 0.9, gain kd/(Tf+dt) = 0.01/0.01 = 1.
        let g = PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.01,
            d_filter_s: 0.009,
            ..gains()
        };
        let k = PidCoefficients::new(&g, 0.001);
        let mut pid = Pid::new();
        pid.update(&k, 0.0, 0.0);
        let d1 = pid.update(&k, 0.0, 0.1).d_nm; // −1·0.1 = −0.1
        let d2 = pid.update(&k, 0.0, 0.1).d_nm; // 0.9·(−0.1) = −0.09
        assert!((d1 + 0.1).abs() < 1e-6, "{d1}");
        assert!((d2 + 0.09).abs() < 1e-6, "{d2}");
    }

    #[test]
    fn tracking_pulls_integral_to_applied() {
        // T_t = dt: one call moves I by the whole difference (applied − commanded).
        let k = PidCoefficients::new(&gains(), 0.001);
        let mut pid = Pid::new();
        for _ in 0..100 {
            pid.update(&k, 1.0, 0.0);
        } // I = 1.0
        pid.track_applied(&k, 1.5, 0.75);
        assert!(
            (pid.integral_nm() - 0.25).abs() < 1e-5,
            "{}",
            pid.integral_nm()
        );
    }

    #[test]
    fn reset_forgets() {
        let k = PidCoefficients::new(&gains(), 0.001);
        let mut pid = Pid::new();
        pid.update(&k, 1.0, 0.0);
        pid.reset();
        assert_eq!(pid, Pid::new());
    }
}
