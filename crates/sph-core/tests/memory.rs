//! The controller's heap per robot stays within its share of the large-swarm budget: 250
//! bytes a robot in all (docs/scale.md §4), less the caller's observation and command
//! (44 bytes), at 10⁵ robots and about 20 neighbours in the kernel's support, serial and (with
//! the `parallel` feature) on two threads.
//!
//! A counting global allocator tracks the live and the peak heap, test-only (the crate itself
//! has no unsafe code). One test per binary, so nothing else allocates meanwhile.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use sph_core::prelude::*;
use sph_core::rng::SplitMix64;

struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let now = LIVE.fetch_add(bytes, Ordering::SeqCst) + bytes;
    PEAK.fetch_max(now, Ordering::SeqCst);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        grew(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::SeqCst);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        // Old and new block may both be live while the contents are copied.
        grew(n);
        let q = unsafe { System.realloc(p, l, n) };
        LIVE.fetch_sub(l.size(), Ordering::SeqCst);
        q
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The caller's share of the 250-byte budget: one observation and one command a robot.
const INPUTS: usize = size_of::<RobotObservation>() + size_of::<Command>();

/// Peak heap bytes per robot of building `n`'s controller and stepping it `steps` times, the
/// swarm on a jittered lattice with about 20 robots in each kernel support, heading for a goal
/// far away (so it keeps its density and records no points).
fn peak_per_robot(n: usize, steps: usize) -> f64 {
    let params = SphParams::default();
    let pitch = (sph_core::math::PI * (params.kappa * params.h).powi(2) / 20.0).sqrt();
    let side = (n as f64).sqrt().ceil() as usize;
    let mut rng = SplitMix64::new(7);
    let mut robots: Vec<RobotObservation> = (0..n)
        .map(|k| {
            let j = pitch / 8.0;
            let p = Vector::new((k % side) as Real, (k / side) as Real) * pitch
                + Vector::new(rng.uniform(-j, j), rng.uniform(-j, j));
            RobotObservation::new(p, rng.uniform(-3.1, 3.1))
        })
        .collect();
    let mut out = vec![Command::default(); n];
    let goal = Vector::new(1.0e3, 1.0e3);
    let base = LIVE.load(Ordering::SeqCst);
    PEAK.store(base, Ordering::SeqCst);
    let mut c = SphController::new(params, n).expect("default parameters are valid");
    for _ in 0..steps {
        c.step(&Observation::new(&robots, Targets::Single(goal)), &mut out).expect("a valid observation");
        for (r, o) in robots.iter_mut().zip(&out) {
            r.position += Vector::new(r.heading.cos(), r.heading.sin()) * (o.forward * 0.1);
            r.heading += o.angular * 0.1;
        }
    }
    (PEAK.load(Ordering::SeqCst) - base) as f64 / n as f64
}

#[test]
fn the_step_of_a_hundred_thousand_robots_stays_within_its_share_of_250_bytes_a_robot() {
    let budget = (250 - INPUTS) as f64;
    let serial = peak_per_robot(100_000, 3);
    eprintln!("serial: {serial:.1} B/robot (budget {budget})");
    assert!(serial <= budget, "serial: {serial:.1} B/robot, budget {budget}");
    #[cfg(feature = "parallel")]
    {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("a pool");
        let two = pool.install(|| peak_per_robot(100_000, 3));
        eprintln!("two threads: {two:.1} B/robot (budget {budget})");
        assert!(two <= budget, "two threads: {two:.1} B/robot, budget {budget}");
    }
}
