//! One full controller step (detector + SPH + obstacle term + conversion to wheel speeds)
//! against the number of robots, at fixed density: the paper's Fig. 6 study.
//!
//! Density: robots on a jittered square lattice whose spacing gives a mean of about 20
//! neighbours inside the kernel's support (π(κh)²/s² ≈ 20; the cost model of the research
//! docs/paper-notes.md §1.3). Each robot's target is its own start point and the robots move
//! exactly as commanded, so the configuration stays at that density; N/20 collision points are
//! scattered over the swarm so the obstacle term does real work, and the point memory is capped
//! at N/10 (see `sph_controller`).
//!
//! The SPH step runs on the widest instruction-set level the CPU has (`sph_core::isa::Isa`; every
//! level gives the same numbers); `controller/sph-obs/grid-baseline` times the build target's
//! own level beside it. `controller/sph-obs/grid-2-threads` runs the grid step in a rayon pool
//! of two threads (sph-core's `parallel` feature; same numbers as one thread).
//!
//! Run: `cargo bench --bench controller` (add `-- --quick` for a fast look).

use std::hint::black_box;

use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use sph_core::isa::Isa;
use sph_core::orca::{OrcaSimulator, circle_scenario, pref_velocity_towards};
use sph_core::prelude::*;
use sph_core::registry::{ControllerKind, build_default};
use sph_core::rng::SplitMix64;
use sph_core::sph::NeighborSearch;

struct Swarm {
    robots: Vec<RobotObservation>,
    targets: Vec<Vector>,
    out: Vec<Command>,
}

fn swarm(n: usize, spacing: Real, seed: u64) -> Swarm {
    let mut rng = SplitMix64::new(seed);
    let side = (n as f64).sqrt().ceil() as usize;
    let robots: Vec<RobotObservation> = (0..n)
        .map(|i| {
            let base = Vector::new((i % side) as Real, (i / side) as Real) * spacing;
            let jitter = Vector::new(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)) * spacing;
            RobotObservation::new(base + jitter, rng.uniform(-core::f32::consts::PI, core::f32::consts::PI))
        })
        .collect();
    let targets = robots.iter().map(|r| r.position).collect();
    Swarm { robots, targets, out: vec![Command::default(); n] }
}

fn sph_controller(n: usize, search: NeighborSearch, s: &Swarm) -> SphController {
    // The scattered points lie 5 cm from some robots' targets, so those robots are held off
    // their targets (f_obs against f_pos) and the stagnation extension keeps filling the
    // minimum with points, which push their neighbours off in turn: over the thousands of
    // benchmark steps the memory would grow without bound (N = 100: 657 points after 1,000
    // steps; none are added with stagnation off). The cap keeps the count at N/10, the steady
    // state being measured.
    let mut params = SphParams { search, ..SphParams::default() };
    params.memory.max_points = Some((n / 10).max(8));
    let mut c = SphController::new(params, n).expect("default parameters are valid");
    let mut rng = SplitMix64::new(99);
    for _ in 0..(n / 20).max(1) {
        let r = s.robots[(rng.next_u64() % n as u64) as usize].position;
        c.add_collision_point(r + Vector::new(0.05, 0.0)).expect("finite point");
    }
    c
}

fn step(c: &mut dyn Controller, s: &mut Swarm, dt: Real) {
    c.step(&Observation::new(&s.robots, Targets::PerRobot(&s.targets)), &mut s.out).expect("valid input");
    for (r, o) in s.robots.iter_mut().zip(&s.out) {
        r.position += o.velocity * dt;
    }
    black_box(&s.out);
}

fn bench_sph(c: &mut Criterion) {
    let params = SphParams::default();
    let spacing = (core::f32::consts::PI * (params.kappa * params.h).powi(2) / 20.0).sqrt();
    let mut g = c.benchmark_group("controller/sph-obs");
    for &n in &[10usize, 100, 1_000, 10_000, 100_000] {
        g.throughput(Throughput::Elements(n as u64));
        if n >= 10_000 {
            g.sample_size(10);
        }
        // `grid` and `all-pairs` run on the widest instruction-set level this CPU has;
        // `grid-baseline` is the grid search on the build target's own (SSE2 on x86-64), for
        // comparison, where the two differ.
        let detected = Isa::detect();
        let runs = [
            (NeighborSearch::Grid, "grid", detected),
            (NeighborSearch::Grid, "grid-baseline", Isa::Baseline),
            (NeighborSearch::AllPairs, "all-pairs", detected),
        ];
        for (search, name, isa) in runs {
            if (search == NeighborSearch::AllPairs && n > 1_000)
                || (name == "grid-baseline" && isa == detected)
            {
                continue;
            }
            let mut s = swarm(n, spacing, 1);
            let mut ctrl = sph_controller(n, search, &s);
            ctrl.set_isa(isa).expect("the baseline and the detected level are available");
            for _ in 0..3 {
                step(&mut ctrl, &mut s, params.period);
            }
            g.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| step(&mut ctrl, &mut s, params.period))
            });
        }
        if n >= 10_000 {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("a pool of two threads");
            let mut s = swarm(n, spacing, 1);
            let mut ctrl = sph_controller(n, NeighborSearch::Grid, &s);
            pool.install(|| {
                for _ in 0..3 {
                    step(&mut ctrl, &mut s, params.period);
                }
            });
            g.bench_function(BenchmarkId::new("grid-2-threads", n), |b| {
                b.iter(|| pool.install(|| step(&mut ctrl, &mut s, params.period)))
            });
        }
    }
    g.finish();
}

/// The swarm controllers by name at the same density (`rvo`, `bound`; `sph-obs` above).
fn bench_named(c: &mut Criterion) {
    let params = SphParams::default();
    let spacing = (core::f32::consts::PI * (params.kappa * params.h).powi(2) / 20.0).sqrt();
    for kind in [ControllerKind::Rvo, ControllerKind::Bound] {
        let mut g = c.benchmark_group(format!("controller/{kind}"));
        for &n in &[10usize, 100, 1_000, 10_000, 100_000] {
            g.throughput(Throughput::Elements(n as u64));
            if n >= 10_000 {
                g.sample_size(10);
            }
            let mut s = swarm(n, spacing, 1);
            let mut ctrl = build_default(kind, n, 0).expect("default parameters are valid");
            for _ in 0..3 {
                step(ctrl.as_mut(), &mut s, params.period);
            }
            g.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter(|| step(ctrl.as_mut(), &mut s, params.period))
            });
        }
        g.finish();
    }
}

/// `OrcaSimulator::step` on RVO2's Circle example at constant arc spacing (circle radius
/// 200·N/250), the set-up in which the reference library was timed (docs/orca-notes.md
/// §3: 0.045 ms at N = 100, 0.48 ms at 1,000, 4.5 ms at 10,000, one core). Each sample is one
/// step from the state after 50 steps (preferred velocities updated every step, as the
/// example does); N = 100,000 has no reference figure of its own (docs/scale.md).
fn bench_orca_circle(c: &mut Criterion) {
    let mut g = c.benchmark_group("orca/circle");
    for &n in &[100usize, 1_000, 10_000, 100_000] {
        // `cargo test --benches` runs each benchmark once, unoptimised: 50 warm-up steps of
        // 10⁵ agents would take minutes there.
        if n > 10_000 && cfg!(debug_assertions) {
            continue;
        }
        g.throughput(Throughput::Elements(n as u64));
        if n >= 10_000 {
            g.sample_size(if n >= 100_000 { 10 } else { 20 });
        }
        let mut sim = circle_scenario(n);
        let goals: Vec<Vector> = (0..n).map(|i| -sim.position(i)).collect();
        let prefs = |sim: &mut OrcaSimulator| {
            for (i, goal) in goals.iter().enumerate() {
                let v = pref_velocity_towards(*goal, sim.position(i));
                sim.set_pref_velocity(i, v);
            }
        };
        for _ in 0..50 {
            prefs(&mut sim);
            sim.step();
        }
        prefs(&mut sim);
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_batched_ref(|| sim.clone(), |s| s.step(), BatchSize::LargeInput)
        });
    }
    g.finish();
}

criterion_group!(benches, bench_sph, bench_named, bench_orca_circle);
criterion_main!(benches);
