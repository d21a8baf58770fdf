//! The SPH controller in a closed loop with ideal kinematics, in free space: reaching the goal,
//! and inactive robots.

use sph_core::prelude::*;
use sph_core::rng::SplitMix64;

mod common;

use common::{cycles_to_goal, place};

#[test]
fn closed_loop_eight_robots_reach_goal_in_free_space() {
    let params = SphParams::default();
    let mut robots = place(&mut SplitMix64::new(21), 8, [0.05, 0.35], [0.25, 0.55]);
    let mut c = SphController::new(params, 8).unwrap();
    c.record_force_terms(true);
    let reached = cycles_to_goal(&mut c, &mut robots, Vector::new(0.75, 0.45), 400);
    let cycles = reached.expect("the swarm did not reach the goal within 40 s");
    // 0.6 m at 0.2 m/s is 3 s; allow the swarm to gather and settle.
    assert!((25..=200).contains(&cycles), "reached after {cycles} cycles");
    // Free space: no detection may fire.
    assert!(c.collision_points().is_empty(), "{:?}", c.collision_points());
}

#[test]
fn inactive_robots_get_zero_commands_and_are_ignored() {
    let params = SphParams::default();
    let robots = [
        RobotObservation::new(Vector::new(0.1, 0.1), 0.0),
        RobotObservation::new(Vector::new(0.12, 0.1), 0.0),
        RobotObservation::new(Vector::new(0.1, 0.15), 0.0),
    ];
    let goal = Targets::Single(Vector::new(0.7, 0.1));
    let mut c = SphController::new(params, 3).unwrap();
    c.record_force_terms(true);
    let mut out = [Command::default(); 3];
    c.step(&Observation::new(&robots, goal).with_active(&[true, false, true]), &mut out).unwrap();
    assert_eq!(out[1].velocity, Vector::zeros());
    let with_mask = c.force_terms().expect("force terms are recorded").to_vec();
    // Same as a swarm of only robots 0 and 2.
    let mut c2 = SphController::new(params, 2).unwrap();
    c2.record_force_terms(true);
    let mut out2 = [Command::default(); 2];
    c2.step(&Observation::new(&[robots[0], robots[2]], goal), &mut out2).unwrap();
    assert!((with_mask[0].sph - c2.force_terms().expect("force terms are recorded")[0].sph).norm() < 1e-6);
    assert!((out[2].velocity - out2[1].velocity).norm() < 1e-6);
}
