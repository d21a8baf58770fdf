//! Settling on per-robot targets (`SphParams::settle`): the body centre is steered onto the
//! target, the swarm terms fade over the last `fade_radius` before it, the approach never
//! slows below `min_speed` outside `stop_radius`, and a swarm with one goal is not touched.

use sph_core::prelude::*;
use sph_core::sph::{ForceTerms, SettleParams};

/// `n` robots in a row 0.06 m apart (within each other's kernel), headings varied.
fn row(n: usize) -> Vec<RobotObservation> {
    (0..n).map(|i| RobotObservation::new(Vector::new(0.3 + 0.06 * i as Real, 0.4), 0.7 * i as Real)).collect()
}

fn with(settle: Option<SettleParams>) -> SphParams {
    SphParams { settle, ..SphParams::default() }
}

/// The force terms of one step from rest.
fn terms(p: SphParams, robots: &[RobotObservation], targets: Targets<'_>) -> Vec<ForceTerms> {
    let mut c = SphController::new(p, robots.len()).unwrap();
    c.record_force_terms(true);
    let mut out = vec![Command::default(); robots.len()];
    c.step(&Observation::new(robots, targets), &mut out).unwrap();
    c.force_terms().expect("force terms are recorded").to_vec()
}

#[test]
fn a_swarm_with_one_goal_is_untouched() {
    let robots = row(6);
    let run = |p: SphParams| {
        let mut c = SphController::new(p, robots.len()).unwrap();
        c.record_force_terms(true);
        let mut out = vec![Command::default(); robots.len()];
        let mut all = Vec::new();
        for _ in 0..5 {
            c.step(&Observation::new(&robots, Targets::Single(Vector::new(0.9, 0.5))), &mut out).unwrap();
            all.extend(out.iter().map(|c| (c.wheels.left.to_bits(), c.wheels.right.to_bits())));
        }
        all
    };
    assert!(SphParams::default().settle.is_some());
    assert_eq!(run(with(Some(SettleParams::default()))), run(with(None)));
}

#[test]
fn the_body_centre_is_steered_onto_the_target() {
    let p = with(Some(SettleParams { body_reference: true, fade_radius: 0.5, ..SettleParams::default() }));
    let robot = [RobotObservation::new(Vector::new(0.3, 0.4), 0.0)];
    let target = [Vector::new(0.4, 0.45)];
    let t = terms(p, &robot, Targets::PerRobot(&target));
    // From rest: f_pos = K_p (q_ref − b).
    let want = (target[0] - robot[0].position) * p.k_p;
    assert!((t[0].position - want).norm() < 1e-6, "{:?} vs {want:?}", t[0].position);
    // The effective centre sits `drive.offset` ahead (heading 0: +x), which the paper's
    // reference uses.
    let q_ref =
        with(Some(SettleParams { body_reference: false, fade_radius: 0.5, ..SettleParams::default() }));
    let t = terms(q_ref, &robot, Targets::PerRobot(&target));
    let q = robot[0].position + Vector::new(p.drive.offset, 0.0);
    assert!((t[0].position - (target[0] - q) * p.k_p).norm() < 1e-6);
}

#[test]
fn the_swarm_terms_fade_linearly_over_the_last_fade_radius() {
    let robots = row(3);
    let settle = SettleParams { body_reference: true, fade_radius: 0.5, ..SettleParams::default() };
    for (d, weight) in [(0.1, 0.2), (0.25, 0.5), (0.6, 1.0)] {
        let targets: Vec<Vector> = robots.iter().map(|r| r.position + Vector::new(0.0, d)).collect();
        let faded = terms(with(Some(settle)), &robots, Targets::PerRobot(&targets));
        let full = terms(with(None), &robots, Targets::PerRobot(&targets));
        for (a, b) in faded.iter().zip(&full) {
            assert!(b.sph.norm() > 1e-3 && b.repulsion.norm() > 1e-3, "the row interacts: {b:?}");
            assert!(
                (a.sph - b.sph * weight).norm() <= 1e-5 * b.sph.norm(),
                "d {d}: {:?} vs {:?}",
                a.sph,
                b.sph
            );
            assert!((a.repulsion - b.repulsion * weight).norm() <= 1e-5 * b.repulsion.norm(), "d {d}");
            assert_eq!(a.density, b.density);
        }
    }
}

/// With `fade_obstacles` the obstacle term of a point beside the robot fades as the square of
/// the swarm terms' weight (0.2² at 0.1 m of a 0.5 m fade); without it, it keeps its full
/// weight.
/// f_obs of one step of a robot at (0.3, 0.4) m with its target at `target` and one collision
/// point at `point`.
fn obstacle_term(settle: Option<SettleParams>, target: Vector, point: Vector) -> Vector {
    let robot = [RobotObservation::new(Vector::new(0.3, 0.4), 0.0)];
    let target = [target];
    let mut c = SphController::new(with(settle), 1).unwrap();
    c.record_force_terms(true);
    c.add_collision_point(point).unwrap();
    let mut out = [Command::default()];
    c.step(&Observation::new(&robot, Targets::PerRobot(&target)), &mut out).unwrap();
    c.force_terms().expect("force terms are recorded")[0].obstacle
}

#[test]
fn the_obstacle_term_fades_with_fade_obstacles() {
    let obstacle = |settle| obstacle_term(settle, Vector::new(0.3, 0.5), Vector::new(0.25, 0.4));
    let full = obstacle(None);
    assert!(full.x > 1e-3, "the point pushes the robot away: {full:?}");
    let faded = obstacle(Some(SettleParams::default()));
    assert!((faded - full * 0.04).norm() < 1e-5 * full.norm(), "{faded:?} vs 0.04 × {full:?}");
    let kept = obstacle(Some(SettleParams { fade_obstacles: false, ..SettleParams::default() }));
    assert_eq!(kept, full);
}

/// Within `obstacle_release` (0.05 m) of its target, f_obs fades further, as d / 0.05 m: at
/// 0.02 m, 0.04² × 0.4 of its full value; with the release off, 0.04².
#[test]
fn the_obstacle_term_is_released_near_the_target() {
    let obstacle = |settle| obstacle_term(settle, Vector::new(0.3, 0.42), Vector::new(0.28, 0.4));
    let full = obstacle(None);
    assert!(full.x > 1e-3, "the point pushes the robot away: {full:?}");
    let released = obstacle(Some(SettleParams::default()));
    let w = 0.02 / 0.5;
    assert!((released - full * (w * w * 0.4)).norm() < 1e-4 * full.norm(), "{released:?} vs {full:?}");
    let off = obstacle(Some(SettleParams { obstacle_release: 0.0, ..SettleParams::default() }));
    assert!((off - full * (w * w)).norm() < 1e-4 * full.norm(), "{off:?} vs {full:?}");
    assert!(SettleParams { obstacle_release: -0.01, ..SettleParams::default() }.validate().is_err());
}

/// One step from rest 2 cm from the target: the spring alone would give 6 mm/s, below the
/// toio's dead zone; the slowest approach raises it to `min_speed`, towards the target. Within
/// `stop_radius`, or with `min_speed = 0`, the state is left as it is.
#[test]
fn the_approach_never_slows_into_the_dead_zone() {
    let speed_after_one_step = |settle: SettleParams, d: Real| {
        let robot = [RobotObservation::new(Vector::new(0.3, 0.4), 0.0)];
        let target = [Vector::new(0.3 + d, 0.4)];
        let mut c = SphController::new(with(Some(settle)), 1).unwrap();
        c.record_force_terms(true);
        let mut out = [Command::default()];
        c.step(&Observation::new(&robot, Targets::PerRobot(&target)), &mut out).unwrap();
        c.velocities()[0]
    };
    let s = SettleParams::default();
    assert!((s.min_speed - sph_core::kinematics::TOIO_DEAD_ZONE_SPEED).abs() < 1e-9);
    let v = speed_after_one_step(s, 0.02);
    assert!((v.norm() - s.min_speed).abs() < 1e-6 && v.x > 0.0 && v.y.abs() < 1e-6, "{v:?}");
    let spring = with(None).k_p * 0.02 * with(None).period;
    let off = speed_after_one_step(SettleParams { min_speed: 0.0, ..s }, 0.02);
    assert!((off.norm() - spring).abs() < 1e-6, "{off:?} vs {spring}");
    let inside = speed_after_one_step(s, 0.003);
    assert!((inside.norm() - with(None).k_p * 0.003 * with(None).period).abs() < 1e-6, "{inside:?}");
}

#[test]
fn a_negative_fade_radius_is_refused_by_name() {
    let p = with(Some(SettleParams { fade_radius: -0.1, ..SettleParams::default() }));
    let e = SphController::new(p, 3).unwrap_err().to_string();
    assert!(e.contains("settle.fade_radius"), "{e}");
    let p = with(Some(SettleParams { min_speed: Real::NAN, ..SettleParams::default() }));
    assert!(SphController::new(p, 3).unwrap_err().to_string().contains("settle.min_speed"));
    assert_eq!(SettleParams::default().weight(0.0), 0.0);
    assert_eq!(SettleParams { fade_radius: 0.0, ..SettleParams::default() }.weight(0.0), 1.0);
}
