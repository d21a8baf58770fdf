//! The formation assignment (`sph_sim::formation::assign::assign`) for 100 and 1,000 robots:
//! a swarm placed at random in a start rectangle on the left matched to a filled square on
//! the right, the case of a formation's first solve (docs/formation.md reports the medians).
//!
//! `cargo bench --bench assignment`

use criterion::{Criterion, criterion_group, criterion_main};
use sph_core::math::{Real, Vector};
use sph_core::rng::SplitMix64;
use sph_sim::formation::assign::assign;
use std::hint::black_box;

/// `n` robots uniformly in a 1 × 3 m rectangle at x ∈ [0, 1]; `n` targets on a square grid of
/// 5 cm pitch to its right.
fn swarm(n: usize) -> (Vec<Vector>, Vec<Vector>) {
    let mut rng = SplitMix64::new(7);
    let robots = (0..n).map(|_| Vector::new(rng.uniform(0.0, 1.0), rng.uniform(0.0, 3.0))).collect();
    let side = (n as f64).sqrt().ceil() as usize;
    let targets = (0..n)
        .map(|i| Vector::new(2.0 + (i % side) as Real * 0.05, 0.5 + (i / side) as Real * 0.05))
        .collect();
    (robots, targets)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("assignment");
    g.sample_size(10);
    for n in [100usize, 1000] {
        let (robots, targets) = swarm(n);
        g.bench_function(format!("hungarian_{n}"), |b| {
            b.iter(|| assign(black_box(&robots), black_box(&targets)).expect("finite positions"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
