//! Large swarms: the goal-fraction series and the time to 95 % in the goal, and the same trial
//! at one and two threads (the SPH step spreads over the pool from 2,048 robots).

use sph_core::registry::{ControllerKind, ControllerParams};
use sph_sim::trial::{GOAL_FRACTION_EVERY, GOAL_FRACTION_MIN_ROBOTS};
use sph_sim::{
    ControllerFactory, ControllerSpec, RobotProfile, Scenario, TrialOptions, TrialRecord, run_trial,
};

/// An open 7 m square field with `count` robots in [0.6, 5.4]² m and the goal disc of radius
/// `radius` at `goal`, `time_limit` s.
fn open_field(count: usize, goal: [f32; 2], radius: f32, time_limit: f32) -> Scenario {
    let text = format!(
        "name = \"open\"\ndescription = \"open field\"\ntime_limit = {time_limit}\n\
         [field]\nwidth = 7.0\nheight = 7.0\n[start]\nmin = [0.6, 0.6]\nmax = [5.4, 5.4]\n\
         [goal]\npoint = [{}, {}]\nradius = {radius}\nspeed_threshold = 0.1\n[robots]\ncount = {count}\n",
        goal[0], goal[1]
    );
    Scenario::from_toml_str(&text, "<test open field>").unwrap_or_else(|e| panic!("{e}"))
}

fn trial(s: &Scenario, threads: usize) -> TrialRecord {
    let kind = ControllerKind::SphObs;
    let spec = ControllerSpec { kind, params: ControllerParams::defaults_for(kind) };
    let opts = TrialOptions { profile: RobotProfile::IDEAL, seed: 4, record_trajectory: false };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
    pool.install(|| {
        let mut c = spec.build(s.robots.count, opts.seed).unwrap_or_else(|e| panic!("{e}"));
        run_trial(s, c.as_mut(), &opts).unwrap_or_else(|e| panic!("{e}"))
    })
}

#[test]
fn goal_fraction_and_time_to_95_percent() {
    // The goal disc covers the start area: every robot is in at the start.
    let s = open_field(GOAL_FRACTION_MIN_ROBOTS, [3.0, 3.0], 3.45, 2.1);
    let r = trial(&s, 1);
    assert!(r.valid, "{:?}", r.invalid_reason);
    let cycles = (r.sim_time_s / 0.1).round() as u64;
    assert_eq!(r.goal_fraction.len() as u64, cycles / GOAL_FRACTION_EVERY + 1, "{:?}", r.goal_fraction);
    assert_eq!(r.goal_fraction[0], 1.0);
    assert_eq!(r.time_to_95_percent_in_goal_s, Some(0.0));
    // A goal far from the start: no robot reaches it in 2 s.
    let far = open_field(GOAL_FRACTION_MIN_ROBOTS, [6.5, 6.5], 0.3, 2.0);
    let r = trial(&far, 1);
    assert!(r.goal_fraction.iter().all(|&f| f == 0.0), "{:?}", r.goal_fraction);
    assert_eq!(r.time_to_95_percent_in_goal_s, None);
    // Below the threshold nothing is recorded (the paper-sized records stay as they were).
    let small = open_field(GOAL_FRACTION_MIN_ROBOTS - 1, [3.0, 3.0], 3.45, 1.0);
    let r = trial(&small, 1);
    assert!(r.goal_fraction.is_empty() && r.time_to_95_percent_in_goal_s.is_none());
}

#[test]
fn a_large_swarm_trial_is_the_same_at_one_and_two_threads() {
    let s = open_field(2100, [5.6, 5.6], 1.3, 0.6);
    let one = trial(&s, 1);
    assert!(one.valid, "{:?}", one.invalid_reason);
    assert!(one.mean_path_length_m > 0.0);
    assert_eq!(one, trial(&s, 2));
}
