//! A warm controller step allocates nothing (the buffers are reused).
//!
//! The only unsafe code in the project: a counting global allocator, test-only.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use sph_core::prelude::*;
use sph_core::rng::SplitMix64;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn warm_sph_step_does_not_allocate() {
    let mut rng = SplitMix64::new(5);
    let n = 500;
    let mut robots: Vec<RobotObservation> = (0..n)
        .map(|_| {
            RobotObservation::new(
                Vector::new(rng.uniform(0.0, 3.0), rng.uniform(0.0, 3.0)),
                rng.uniform(-3.0, 3.0),
            )
        })
        .collect();
    // The detector runs in full but its threshold is out of reach, so the point set (the one
    // buffer that legitimately grows) stays as it is; robots stand still, so the neighbour
    // lists keep their size too.
    let params = SphParams {
        detector: sph_core::detector::DetectorParams { threshold: 1.0e9, ..Default::default() },
        ..SphParams::default()
    };
    let mut c = SphController::new(params, n).unwrap();
    for k in 0..60 {
        c.add_collision_point(Vector::new(k as Real * 0.05, 1.5)).unwrap();
    }
    let mut out = vec![Command::default(); n];
    let goal = Targets::Single(Vector::new(1.5, 1.5));
    let mut cycle = |robots: &mut Vec<RobotObservation>, out: &mut Vec<Command>| {
        c.step(&Observation::new(robots, goal), out).unwrap();
        // Headings change every cycle (so effective centres and cell order do too).
        for (r, o) in robots.iter_mut().zip(out.iter()) {
            r.heading += 0.01 * o.angular.signum();
        }
    };
    for _ in 0..3 {
        cycle(&mut robots, &mut out);
    }
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..10 {
        cycle(&mut robots, &mut out);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "{} allocations in 10 warm steps", after - before);
}
