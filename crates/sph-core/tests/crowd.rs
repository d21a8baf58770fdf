//! The extensions that make the SPH controller scale with the robot count (see
//! `docs/extensions.md`, "More robots"): volume-weighted repulsion, the jam guard along the
//! tracking gap and the stagnation detector's queue guard.

use sph_core::detector::{DetectorParams, StagnationParams};
use sph_core::math::PI;
use sph_core::prelude::*;
use sph_core::rng::SplitMix64;
use sph_core::sph::ForceTerms;

/// `n` robots on a hexagonal lattice of spacing `s` (m) round the origin, nearest sites first.
fn hex_cluster(n: usize, s: Real) -> Vec<Vector> {
    let mut sites = Vec::new();
    for i in -8i32..=8 {
        for j in -8i32..=8 {
            let (x, y) = ((i as Real + 0.5 * j as Real) * s, j as Real * s * 0.866_025_4);
            sites.push(Vector::new(x, y));
        }
    }
    sites.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    sites.truncate(n);
    sites
}

/// The force terms of one step on robots at `q` (still, heading 0) with target the origin.
fn terms(params: SphParams, q: &[Vector]) -> Vec<ForceTerms> {
    // Body centres such that the effective centres are `q`.
    let robots: Vec<RobotObservation> =
        q.iter().map(|p| RobotObservation::new(p - Vector::new(params.drive.offset, 0.0), 0.0)).collect();
    let mut c = SphController::new(params, q.len()).unwrap();
    let mut out = vec![Command::default(); q.len()];
    c.step(&Observation::new(&robots, Targets::Single(Vector::zeros())), &mut out).unwrap();
    c.force_terms().to_vec()
}

/// The largest outward (away from the cluster's centre) repulsion on a robot of the cluster.
fn max_outward_repulsion(params: SphParams, n: usize) -> Real {
    let q = hex_cluster(n, 0.05);
    terms(params, &q)
        .iter()
        .zip(&q)
        .map(|(t, p)| if p.norm() > 0.0 { t.repulsion.dot(&p.normalize()) } else { 0.0 })
        .fold(0.0, Real::max)
}

#[test]
fn weighted_repulsion_does_not_grow_with_the_robot_count() {
    // Eq. 6 as written sums over every neighbour in the wide kernel (support 2h = 0.5 m): on a
    // cluster's rim it grows with the count like a 2-D Coulomb field, so a larger swarm spreads
    // wider. Volume-weighted, it is an interpolant: bounded as the count grows.
    let paper = SphParams { repulsion_density: None, ..SphParams::default() };
    let weighted = SphParams::default();
    let (p8, p32) = (max_outward_repulsion(paper, 8), max_outward_repulsion(paper, 32));
    let (w8, w32) = (max_outward_repulsion(weighted, 8), max_outward_repulsion(weighted, 32));
    assert!(p32 > 1.8 * p8, "paper form: rim repulsion {p8} at 8 robots, {p32} at 32");
    assert!(w32 < 1.25 * w8, "weighted: rim repulsion {w8} at 8 robots, {w32} at 32");
    // At the paper's eight robots the two forms are of the same size (the reference density
    // is about an eight-robot cluster's).
    assert!((0.5..2.0).contains(&(w8 / p8)), "8 robots: weighted {w8}, paper {p8}");
}

#[test]
fn weighted_repulsion_is_antisymmetric() {
    // The pair weight is symmetric, so the pair terms still cancel: Σ f_rep = 0.
    let q = hex_cluster(19, 0.05);
    let t = terms(SphParams::default(), &q);
    let sum: Vector = t.iter().map(|t| t.repulsion).sum();
    let scale = t.iter().map(|t| t.repulsion.norm()).fold(0.0, Real::max);
    assert!(sum.norm() <= 1e-4 * scale, "Σ f_rep = {sum:?}, largest {scale}");
}

/// Integrate differential-drive robots exactly from their wheel speeds (no physics).
fn integrate(robots: &mut [RobotObservation], out: &[Command], dd: &DiffDrive, dt: Real) {
    let sub = 10;
    let h = dt / sub as Real;
    for (r, c) in robots.iter_mut().zip(out) {
        let (v, w) = dd.unicycle(c.wheels);
        for _ in 0..sub {
            let (s, co) = r.heading.sin_cos();
            r.position += Vector::new(co, s) * (v * h);
            r.heading += w * h;
        }
    }
}

/// Cycles until all `n` robots, started in [0.03, 0.3] × [0.1, 0.8] m, have their body centres
/// within 0.15 m of (0.75, 0.45) and move at most 0.1 m/s (the trial protocol's success test),
/// in free space with ideal kinematics; `None` within 60 s.
fn cycles_to_settle(params: SphParams, n: usize, seed: u64) -> Option<usize> {
    let mut rng = SplitMix64::new(seed);
    let mut robots: Vec<RobotObservation> = Vec::new();
    while robots.len() < n {
        let p = Vector::new(rng.uniform(0.05, 0.28), rng.uniform(0.12, 0.78));
        if robots.iter().all(|r| (r.position - p).norm() >= 0.05) {
            robots.push(RobotObservation::new(p, rng.uniform(-PI, PI)));
        }
    }
    let goal = Vector::new(0.75, 0.45);
    let mut c = SphController::new(params, n).unwrap();
    let mut out = vec![Command::default(); n];
    let mut prev: Vec<Vector> = robots.iter().map(|r| r.position).collect();
    for k in 0..600 {
        c.step(&Observation::new(&robots, Targets::Single(goal)), &mut out).unwrap();
        integrate(&mut robots, &out, &params.drive, params.period);
        let inside = robots.iter().all(|r| (r.position - goal).norm() <= 0.15);
        let slow = robots.iter().zip(&prev).all(|(r, p)| (r.position - p).norm() / params.period <= 0.1);
        prev = robots.iter().map(|r| r.position).collect();
        if inside && slow {
            return Some(k + 1);
        }
    }
    None
}

#[test]
fn twenty_four_robots_settle_in_the_goal_disc_in_free_space() {
    // No obstacles, no robot–robot contact model: the fluid's own equilibrium must fit the
    // 0.15 m goal disc. With eq. 6 as written it covers more than the disc at this count.
    for seed in [1, 2, 3] {
        let cycles = cycles_to_settle(SphParams::default(), 24, seed);
        assert!(cycles.is_some_and(|k| k <= 300), "seed {seed}: settled after {cycles:?} cycles");
        let paper_rep = SphParams { repulsion_density: None, ..SphParams::default() };
        assert_eq!(cycles_to_settle(paper_rep, 24, seed), None, "seed {seed}: eq. 6 as written settled");
    }
}

/// Two robots held still, 0.6 m from their common target with robot 1 just ahead of robot 0
/// on the way, and a collision point ahead of both (so the obstacle term acts): the number of
/// stagnation points recorded in `cycles` cycles.
fn queued_points(queue_guard: bool, cycles: usize) -> usize {
    let st = StagnationParams { queue_guard, ..StagnationParams::default() };
    let params = SphParams {
        detector: DetectorParams { threshold: 1.0e9, stagnation: Some(st), ..SphParams::default().detector },
        ..SphParams::default()
    };
    let mut c = SphController::new(params, 2).unwrap();
    c.add_collision_point(Vector::new(0.36, 0.2)).unwrap();
    let robots = [
        RobotObservation::new(Vector::new(0.2, 0.2), 0.0),
        RobotObservation::new(Vector::new(0.245, 0.2), 0.0),
    ];
    let obs = Observation::new(&robots, Targets::Single(Vector::new(0.8, 0.2)));
    let mut out = [Command::default(); 2];
    for _ in 0..cycles {
        c.step(&obs, &mut out).unwrap();
    }
    c.collision_points().len() - 1
}

#[test]
fn queue_guard_records_no_point_behind_a_neighbour() {
    // 35 cycles: each still robot is due a point every 10 cycles (after the first, which has
    // no observed velocity). Without the guard both robots record; with it only the robot in
    // front, whose way to the target no robot blocks.
    assert_eq!(queued_points(false, 35), 6);
    assert_eq!(queued_points(true, 35), 3);
}

/// Robot 0 slides sideways at 0.3 m/s, pushed by robot 1 just below it (0.04 m), while both
/// are commanded along +x: the number of points recorded in `cycles` cycles.
fn pushed_points(jam_along_gap: bool, cycles: usize) -> usize {
    let params = SphParams {
        detector: DetectorParams { jam_along_gap, stagnation: None, ..SphParams::default().detector },
        ..SphParams::default()
    };
    let mut c = SphController::new(params, 2).unwrap();
    let mut out = [Command::default(); 2];
    let target = Targets::Single(Vector::new(0.9, 0.3));
    for k in 0..cycles {
        let lift = Vector::new(0.02, 0.03) * k as Real;
        let robots = [
            RobotObservation::new(Vector::new(0.2, 0.24) + lift, 0.0),
            RobotObservation::new(Vector::new(0.2, 0.20) + lift, 0.0),
        ];
        c.step(&Observation::new(&robots, target), &mut out).unwrap();
    }
    c.collision_points().len()
}

#[test]
fn jam_guard_along_the_gap_ignores_a_robot_pushed_by_its_neighbour() {
    // Robot 0's gap v_cmd − v' points down, at the robot pushing it: not an obstacle. Robot 1
    // has nothing below it, so its gap (a push from nothing it can see) is recorded either way.
    // Looking along the command (+x) the guard sees neither neighbour, and both record.
    let (along_gap, along_cmd) = (pushed_points(true, 8), pushed_points(false, 8));
    assert!(along_gap >= 1, "robot 1 must still record: {along_gap}");
    assert!(along_gap < along_cmd, "along the gap {along_gap} points, along the command {along_cmd}");
}

#[test]
fn reference_density_is_the_papers_packed_swarm() {
    // ρ_r is the kernel density at the centre of the paper's 8 robots packed at 0.05 m.
    let p = SphParams::default();
    let rho8 = sph_core::sph::crowd_density(p.h, p.kappa, 8, 0.05, p.mass);
    assert!((rho8 - 38.97).abs() < 0.01, "{rho8}");
    assert_eq!(p.repulsion_density, Some(rho8.round()));
    // The same rule at 24 robots: three times the crowd, well past the reference.
    let rho24 = sph_core::sph::crowd_density(p.h, p.kappa, 24, 0.05, p.mass);
    assert!(rho24 > 2.5 * rho8, "{rho24}");
}
