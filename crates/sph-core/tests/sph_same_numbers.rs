//! The fast paths of the SPH step give the reference's numbers: the cell grid against all
//! pairs, the point-side obstacle pass against the per-robot sum, and every instruction-set
//! level against the baseline, bit for bit.

use sph_core::isa::Isa;
use sph_core::prelude::*;
use sph_core::rng::SplitMix64;
use sph_core::sph::NeighborSearch;

mod common;

use common::{forces, obs_at, random_swarm, scale};

fn grid_and_pairs(p: &[Vector], h: &[Real], v: &[Vector], goal: Vector, params: SphParams) {
    let g = forces(SphParams { search: NeighborSearch::Grid, ..params }, p, h, v, goal);
    let a = forces(SphParams { search: NeighborSearch::AllPairs, ..params }, p, h, v, goal);
    let s = scale(&a);
    for (i, (x, y)) in g.iter().zip(&a).enumerate() {
        assert!(
            (x.density - y.density).abs() <= 1e-5 * y.density,
            "robot {i}: ρ {} vs {}",
            x.density,
            y.density
        );
        assert!((x.sph - y.sph).norm() <= 1e-5 * s, "robot {i}: f_sph {:?} vs {:?}", x.sph, y.sph);
        assert!((x.repulsion - y.repulsion).norm() <= 1e-5 * s, "robot {i}");
    }
}

#[test]
fn grid_matches_all_pairs_on_random_swarms() {
    let mut rng = SplitMix64::new(9);
    for &(n, side, h) in
        &[(1usize, 0.1, 0.25), (8, 0.2, 0.25), (100, 1.5, 0.25), (400, 1.0, 0.06), (1000, 5.0, 0.1)]
    {
        let (p, hd) = random_swarm(&mut rng, n, side);
        let v: Vec<Vector> =
            (0..n).map(|_| Vector::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2))).collect();
        grid_and_pairs(&p, &hd, &v, Vector::new(0.5, 0.5), SphParams { h, ..SphParams::default() });
    }
}

#[test]
fn grid_matches_all_pairs_with_robots_on_cell_borders() {
    // Effective centres on a lattice of exactly the cell width (κh = 0.12 m), heading 0, so
    // body centres sit d behind them.
    let params = SphParams { h: 0.06, ..SphParams::default() };
    let d = params.drive.offset;
    let c = 0.12;
    let p: Vec<Vector> = (0..64).map(|i| Vector::new((i % 8) as Real * c - d, (i / 8) as Real * c)).collect();
    let hd = vec![0.0; p.len()];
    let mut rng = SplitMix64::new(10);
    let v: Vec<Vector> =
        (0..p.len()).map(|_| Vector::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2))).collect();
    grid_and_pairs(&p, &hd, &v, Vector::new(0.5, 0.5), params);
}

/// One step with collision points; returns the obstacle terms.
fn obstacle_terms(
    params: SphParams,
    pos: &[Vector],
    head: &[Real],
    goals: &[Vector],
    pts: &[Vector],
) -> Vec<Vector> {
    let mut c = SphController::new(params, pos.len()).unwrap();
    c.record_force_terms(true);
    for p in pts {
        c.add_collision_point(*p).unwrap();
    }
    let robots = obs_at(pos, head);
    let mut out = vec![Command::default(); pos.len()];
    c.step(&Observation::new(&robots, Targets::PerRobot(goals)), &mut out).unwrap();
    c.force_terms().expect("force terms are recorded").iter().map(|t| t.obstacle).collect()
}

#[test]
fn obstacle_term_from_the_points_side_equals_the_per_robot_sum() {
    // The grid search sums eq. 13 from the points' side (each point queries the robots'
    // grid); all-pairs asks per robot. Both add a robot's points in the same order, so the
    // terms must be identical to the bit, with and without the goal horizon, below and above
    // the point-grid threshold, and with a wider obstacle kernel (which falls back to the
    // per-robot query in the grid search too).
    let mut rng = SplitMix64::new(11);
    let (pos, hd) = random_swarm(&mut rng, 300, 3.0);
    let goals: Vec<Vector> =
        (0..300).map(|_| Vector::new(rng.uniform(0.0, 3.0), rng.uniform(0.0, 3.0))).collect();
    for npts in [5usize, 30, 200] {
        let pts: Vec<Vector> =
            (0..npts).map(|_| Vector::new(rng.uniform(-0.2, 3.2), rng.uniform(-0.2, 3.2))).collect();
        for params in [
            SphParams::default(),
            SphParams { goal_horizon: None, ..SphParams::default() },
            SphParams { h_obs: Some(0.3), ..SphParams::default() },
            SphParams { max_obs_accel: Some(0.5), ..SphParams::default() },
        ] {
            let g =
                obstacle_terms(SphParams { search: NeighborSearch::Grid, ..params }, &pos, &hd, &goals, &pts);
            let a = obstacle_terms(
                SphParams { search: NeighborSearch::AllPairs, ..params },
                &pos,
                &hd,
                &goals,
                &pts,
            );
            assert!(a.iter().filter(|f| f.norm() > 0.0).count() > npts.min(10), "points reach robots");
            for (i, (x, y)) in g.iter().zip(&a).enumerate() {
                assert_eq!(x, y, "robot {i}, {npts} points, {params:?}");
            }
        }
    }
}

/// Every command, collision point and detection count of a closed loop in which robots cross
/// an unseen disc (a robot whose next position falls inside it does not move, so the
/// detector fires and the points' term acts), on instruction-set level `isa`.
fn crossing_run(params: SphParams, isa: Isa) -> (Vec<u32>, Vec<u32>, u64) {
    let mut rng = SplitMix64::new(5);
    let n = 400;
    let (pos, hd) = random_swarm(&mut rng, n, 3.0);
    let goals: Vec<Vector> = pos.iter().map(|p| Vector::new(3.0, 3.0) - p).collect();
    let mut robots = obs_at(&pos, &hd);
    let mut c = SphController::new(params, n).unwrap();
    c.record_force_terms(true);
    c.set_isa(isa).unwrap();
    assert_eq!(c.isa(), isa);
    let mut out = vec![Command::default(); n];
    let mut bits = Vec::new();
    let centre = Vector::new(1.5, 1.5);
    for _ in 0..150 {
        c.step(&Observation::new(&robots, Targets::PerRobot(&goals)), &mut out).unwrap();
        for (r, o) in robots.iter_mut().zip(&out) {
            bits.extend([o.velocity.x, o.velocity.y, o.wheels.left, o.wheels.right].map(Real::to_bits));
            let next = r.position + o.velocity * params.period;
            if (next - centre).norm() > 0.3 {
                r.position = next;
            }
            r.heading += o.angular * params.period;
        }
    }
    let points = c.collision_points().iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]).collect();
    (bits, points, c.detections())
}

#[test]
fn every_isa_gives_the_same_bits() {
    // The step is compiled once per instruction-set level (SSE2, AVX2, AVX-512 with a
    // compress-store scan); all must give the baseline's numbers exactly. Levels this CPU
    // lacks cannot be run and are refused by name.
    for params in [
        SphParams::default(),
        SphParams::paper(),
        SphParams { search: NeighborSearch::AllPairs, ..SphParams::default() },
    ] {
        let base = crossing_run(params, Isa::Baseline);
        assert!(base.2 > 0 && !base.1.is_empty(), "the disc is detected: {} detections", base.2);
        for isa in Isa::ALL.into_iter().filter(|i| i.is_available()) {
            let run = crossing_run(params, isa);
            assert!(run.0 == base.0, "{} commands differ from the baseline's", isa.name());
            assert_eq!((run.1, run.2), (base.1.clone(), base.2), "{} points differ", isa.name());
        }
    }
    for isa in Isa::ALL.into_iter().filter(|i| !i.is_available()) {
        let mut c = SphController::new(SphParams::default(), 1).unwrap();
        c.record_force_terms(true);
        let e = c.set_isa(isa).unwrap_err();
        assert_eq!(e, CoreError::IsaUnavailable(isa.name()));
        assert_eq!(c.isa(), Isa::detect());
    }
}
