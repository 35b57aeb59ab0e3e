//! 100 000 steps under a counting global allocator: the step must not allocate.
//!
//! The crate is `#![no_std]` without `alloc`, so it *cannot* allocate; this test
//! guards the promise against a future change (a `Vec` in a dependency, a
//! formatted panic message) all the same. It is the only test in this binary, so
//! no other test thread allocates while it counts.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use slipctl_core::{BodyTwist, ControllerConfig, Inputs};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn hundred_thousand_steps_allocate_nothing() {
    let mut ctl = ControllerConfig::paper().try_build().unwrap();
    let mut inputs = Inputs::<7> {
        twist: BodyTwist {
            vx_m_s: 0.25,
            ..BodyTwist::default()
        },
        ..Inputs::default()
    };
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut checksum = 0.0f32;
    for k in 0..100_000u32 {
        // Varying inputs, a NaN now and then, so every branch runs.
        let phase = k as f32 * 1e-3;
        for (i, w) in inputs.omega_rad_s.iter_mut().enumerate() {
            *w = libm::sinf(phase + i as f32) * 5.0;
        }
        inputs.body.alpha_rad = libm::sinf(phase * 0.1) * 0.8;
        if k % 997 == 0 {
            inputs.omega_rad_s[2] = f32::NAN;
        }
        checksum += ctl.step(&inputs).c;
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(checksum > 0.0);
    assert_eq!(after - before, 0, "the step allocated");
}
