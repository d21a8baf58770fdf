//! Helpers shared by the integration tests: the closed-loop ones here, the ORCA/RVO ones in
//! [`orca`].
// Each test file is its own crate and uses only some of the helpers.
#![allow(dead_code)]

pub mod orca;

use sph_core::math::PI;
use sph_core::prelude::*;
use sph_core::rng::SplitMix64;
use sph_core::sph::ForceTerms;

/// Integrate differential-drive robots exactly from their wheel speeds (no physics), in ten
/// substeps of the control period `dt` (s).
pub fn integrate(robots: &mut [RobotObservation], out: &[Command], dd: &DiffDrive, dt: Real) {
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

/// `n` robots placed uniformly in `[lo, hi]` (m) with centres at least 0.05 m apart (the
/// 45 mm caps do not overlap), headings uniform in [−π, π).
pub fn place(
    rng: &mut sph_core::rng::SplitMix64,
    n: usize,
    lo: [Real; 2],
    hi: [Real; 2],
) -> Vec<RobotObservation> {
    let mut robots: Vec<RobotObservation> = Vec::new();
    while robots.len() < n {
        let p = Vector::new(rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]));
        if robots.iter().all(|r| (r.position - p).norm() >= 0.05) {
            robots.push(RobotObservation::new(p, rng.uniform(-sph_core::math::PI, sph_core::math::PI)));
        }
    }
    robots
}

/// Closed loop of `c` on `robots` with ideal kinematics towards `goal` until the trial
/// protocol's success test passes (every body centre within 0.15 m of the goal, every robot
/// at most 0.1 m/s): the cycle it passed on, or `None` within `max_cycles`.
pub fn cycles_to_goal(
    c: &mut SphController,
    robots: &mut [RobotObservation],
    goal: Vector,
    max_cycles: usize,
) -> Option<usize> {
    let params = *c.params();
    let mut out = vec![Command::default(); robots.len()];
    let mut prev: Vec<Vector> = robots.iter().map(|r| r.position).collect();
    for k in 0..max_cycles {
        c.step(&Observation::new(robots, Targets::Single(goal)), &mut out).unwrap();
        integrate(robots, &out, &params.drive, params.period);
        let inside = robots.iter().all(|r| (r.position - goal).norm() <= 0.15);
        let slow = robots.iter().zip(&prev).all(|(r, p)| (r.position - p).norm() / params.period <= 0.1);
        prev = robots.iter().map(|r| r.position).collect();
        if inside && slow {
            return Some(k + 1);
        }
    }
    None
}

/// Observations of robots at `points` with `headings`.
pub fn obs_at(points: &[Vector], headings: &[Real]) -> Vec<RobotObservation> {
    points.iter().zip(headings).map(|(p, h)| RobotObservation::new(*p, *h)).collect()
}

/// `n` robots uniform in the square `[0, side]²` (m), headings uniform in [−π, π).
pub fn random_swarm(rng: &mut SplitMix64, n: usize, side: Real) -> (Vec<Vector>, Vec<Real>) {
    let p = (0..n).map(|_| Vector::new(rng.uniform(0.0, side), rng.uniform(0.0, side))).collect();
    let h = (0..n).map(|_| rng.uniform(-PI, PI)).collect();
    (p, h)
}

/// One step from the given state; returns the force terms.
pub fn forces(
    params: SphParams,
    pos: &[Vector],
    head: &[Real],
    vel: &[Vector],
    goal: Vector,
) -> Vec<ForceTerms> {
    let n = pos.len();
    let mut c = SphController::new(params, n).unwrap();
    c.record_force_terms(true);
    c.set_velocities(vel).unwrap();
    let robots = obs_at(pos, head);
    let mut out = vec![Command::default(); n];
    c.step(&Observation::new(&robots, Targets::Single(goal)), &mut out).unwrap();
    c.force_terms().expect("force terms are recorded").to_vec()
}

/// The largest ‖f_sph + f_rep‖ of a step (m/s², at least 1e-6): the scale of a tolerance.
pub fn scale(f: &[ForceTerms]) -> Real {
    f.iter().map(|t| (t.sph + t.repulsion).norm()).fold(0.0, Real::max).max(1e-6)
}
