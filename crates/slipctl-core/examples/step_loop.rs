//! Runs the step in a loop, for profilers: `cargo run --release -p slipctl-core
//! --example step_loop -- 100000` under `valgrind --tool=callgrind` or `perf`.

use std::hint::black_box;

use slipctl_core::{BodyConfiguration, BodyTwist, ControllerConfig, Inputs};

fn main() {
    let steps: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100_000);
    let mut ctl = ControllerConfig::paper()
        .try_build()
        .expect("paper config is valid");
    let dir = [1.0f32, 0.0, -1.0, 1.0, 1.0, 0.0, -1.0];
    let mut c_sum = 0.0f32;
    for k in 0..steps {
        let phase = (k % 1000) as f32 * 1e-3;
        let mut omega = dir.map(|d| d * 3.6);
        omega[3] = 3.6 + phase;
        let inputs = Inputs {
            omega_rad_s: omega,
            twist: BodyTwist {
                vx_m_s: 0.25,
                ..BodyTwist::default()
            },
            body: BodyConfiguration {
                theta_a_rad: 0.2 * phase,
                theta_b_rad: 0.3 * phase,
                alpha_rad: 0.5 * phase,
            },
        };
        c_sum += ctl.step(black_box(&inputs)).c;
    }
    println!("mean c = {}", c_sum / steps as f32);
}
