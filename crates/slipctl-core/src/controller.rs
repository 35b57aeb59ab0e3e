//! The 1 kHz step: kinematics → PID → slip estimation → coordination.

use crate::config::{ControllerConfig, KinematicsMode, SlipMode};
use crate::kinematics::{BodyConfiguration, BodyTwist, Factors, ResolvedRow};
use crate::pid::{Pid, PidCoefficients};
use crate::slip;
use crate::status::Status;

/// What the controller reads every period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs<const N: usize> {
    /// Measured wheel speeds [rad/s] at the wheel shaft, each in its own positive
    /// direction (the sign convention of eq. 2).
    pub omega_rad_s: [f32; N],
    /// Body velocity command Ẋ.
    pub twist: BodyTwist,
    /// Measured body configuration (θa, θb, α).
    pub body: BodyConfiguration,
}

impl<const N: usize> Default for Inputs<N> {
    fn default() -> Self {
        Inputs {
            omega_rad_s: [0.0; N],
            twist: BodyTwist::default(),
            body: BodyConfiguration::default(),
        }
    }
}

impl<const N: usize> Inputs<N> {
    fn is_finite(&self) -> bool {
        let t = &self.twist;
        let b = &self.body;
        self.omega_rad_s.iter().all(|v| v.is_finite())
            && [
                t.vx_m_s,
                t.vy_m_s,
                t.yaw_rate_rad_s,
                b.theta_a_rad,
                b.theta_b_rad,
                b.alpha_rad,
            ]
            .iter()
            .all(|v| v.is_finite())
    }
}

/// Everything one step computed, for the actuators and the telemetry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs<const N: usize> {
    /// Wheel speed references from eq. (1) [rad/s].
    pub omega_ref_rad_s: [f32; N],
    /// PID proportional terms [N·m].
    pub p_nm: [f32; N],
    /// PID integral terms [N·m].
    pub i_nm: [f32; N],
    /// PID derivative terms [N·m].
    pub d_nm: [f32; N],
    /// PID outputs τ_i, limited [N·m].
    pub tau_nm: [f32; N],
    /// Whether each wheel took part in the comparison.
    pub active: [bool; N],
    /// Whether each wheel met both slip conditions.
    pub slipping: [bool; N],
    /// Slip coefficients c_i (eq. 6).
    pub c_i: [f32; N],
    /// c = min c_i, as applied (1 in the standard mode).
    pub c: f32,
    /// τ_out,i = c·τ_i: the torques to send [N·m].
    pub tau_out_nm: [f32; N],
    /// The guards that acted.
    pub status: Status,
}

impl<const N: usize> Outputs<N> {
    /// Zero torque everywhere, c = 1: the documented safe output.
    pub const fn safe(status: Status) -> Self {
        Outputs {
            omega_ref_rad_s: [0.0; N],
            p_nm: [0.0; N],
            i_nm: [0.0; N],
            d_nm: [0.0; N],
            tau_nm: [0.0; N],
            active: [false; N],
            slipping: [false; N],
            c_i: [1.0; N],
            c: 1.0,
            tau_out_nm: [0.0; N],
            status,
        }
    }
}

/// The plural-wheel traction controller for `N` wheels. Built only from a
/// validated configuration, so [`Controller::step`] has no error path.
#[derive(Clone, Debug)]
pub struct Controller<const N: usize> {
    config: ControllerConfig<N>,
    coefficients: PidCoefficients,
    rows: [ResolvedRow; N],
    inv_radius: f32,
    pids: [Pid; N],
}

impl<const N: usize> Controller<N> {
    /// Builds from a configuration that has passed `validate`.
    pub(crate) fn from_valid(config: ControllerConfig<N>) -> Self {
        Controller {
            coefficients: PidCoefficients::new(&config.pid, config.period_s),
            rows: core::array::from_fn(|i| {
                ResolvedRow::new(&config.layout[i], config.r1_m, config.r2_m)
            }),
            inv_radius: 1.0 / config.wheel_radius_m,
            config,
            pids: [Pid::new(); N],
        }
    }

    /// Validates `config` and builds a controller at rest.
    pub fn new(config: ControllerConfig<N>) -> Result<Self, crate::ConfigError> {
        config.try_build()
    }

    /// The configuration this controller was built from.
    pub fn config(&self) -> &ControllerConfig<N> {
        &self.config
    }

    /// Every PID back to rest (integrals, filters, last measurements).
    pub fn reset(&mut self) {
        for pid in &mut self.pids {
            pid.reset();
        }
    }

    /// One control period. Never fails, allocates or panics; a non-finite input
    /// gives [`Outputs::safe`] with `NONFINITE_INPUT` and leaves the PID state as
    /// it was, so one bad sample does not poison the integrators.
    #[cfg_attr(feature = "no-panic", no_panic::no_panic)]
    pub fn step(&mut self, inputs: &Inputs<N>) -> Outputs<N> {
        if !inputs.is_finite() {
            return Outputs::safe(Status(Status::NONFINITE_INPUT));
        }
        let cfg = &self.config;
        let mut out = Outputs::safe(Status::empty());

        let factors = match cfg.kinematics_mode {
            KinematicsMode::Body => Factors::at(&inputs.body, cfg.cos_floor),
            KinematicsMode::Fixed => Factors::UNDEFORMED,
        };
        out.status
            .set_if(Status::KINEMATICS_SATURATED, factors.saturated);

        let mut limited = false;
        let wheels = self
            .rows
            .iter()
            .zip(&inputs.omega_rad_s)
            .zip(&mut self.pids)
            .zip(&mut out.omega_ref_rad_s)
            .zip(&mut out.p_nm)
            .zip(&mut out.i_nm)
            .zip(&mut out.d_nm)
            .zip(&mut out.tau_nm);
        for (((((((row, &omega), pid), reference), p), i), d), tau) in wheels {
            *reference = row.omega_ref_rad_s(&factors, self.inv_radius, &inputs.twist);
            let terms = pid.update(&self.coefficients, *reference, omega);
            limited |= terms.saturated;
            *p = terms.p_nm;
            *i = terms.i_nm;
            *d = terms.d_nm;
            *tau = terms.output_nm;
        }
        out.status.set_if(Status::TORQUE_LIMITED, limited);

        // The inputs were checked above and the torques are limited.
        let slip = slip::estimate_fixed(
            &out.omega_ref_rad_s,
            &inputs.omega_rad_s,
            &out.tau_nm,
            &cfg.slip,
        );
        out.active = slip.active;
        out.slipping = slip.slipping;
        out.c_i = slip.c_i;
        let summary = slip.summary;
        out.status.insert(summary.status.0);

        out.c = match cfg.slip_mode {
            SlipMode::Proposed => summary.c,
            SlipMode::Standard => 1.0,
        };
        out.status.set_if(Status::TORQUE_SCALED, out.c < 1.0);
        for (tau_out, &tau) in out.tau_out_nm.iter_mut().zip(&out.tau_nm) {
            *tau_out = out.c * tau;
        }
        if cfg.integrator_sees_c && out.c < 1.0 {
            for ((pid, &tau), &applied) in
                self.pids.iter_mut().zip(&out.tau_nm).zip(&out.tau_out_nm)
            {
                pid.track_applied(&self.coefficients, tau, applied);
            }
        }
        out
    }
}
