//! The extension that lets the SPH controller settle any robot count in the goal:
//! crowd-weighted repulsion (`SphParams::repulsion_density`; docs/extensions.md §4).

use sph_core::prelude::*;
use sph_core::rng::SplitMix64;
use sph_core::sph::ForceTerms;

mod common;

use common::{cycles_to_goal, place};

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
    c.record_force_terms(true);
    let mut out = vec![Command::default(); q.len()];
    c.step(&Observation::new(&robots, Targets::Single(Vector::zeros())), &mut out).unwrap();
    c.force_terms().expect("force terms are recorded").to_vec()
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

/// Cycles until all `n` robots, started in [0.03, 0.3] × [0.1, 0.8] m, have their body centres
/// within 0.15 m of (0.75, 0.45) and move at most 0.1 m/s (the trial protocol's success test),
/// in free space with ideal kinematics; `None` within 60 s.
fn cycles_to_settle(params: SphParams, n: usize, seed: u64) -> Option<usize> {
    let mut robots = place(&mut SplitMix64::new(seed), n, [0.05, 0.12], [0.28, 0.78]);
    let mut c = SphController::new(params, n).unwrap();
    c.record_force_terms(true);
    cycles_to_goal(&mut c, &mut robots, Vector::new(0.75, 0.45), 600)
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
