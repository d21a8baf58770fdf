//! The detectors through the whole SPH controller: the tracking-gap detector's timing (eq.
//! 11–12), the stagnation detector, and the goal horizon of the obstacle term.

use sph_core::detector::{DetectorParams, StagnationParams};
use sph_core::prelude::*;

#[test]
fn stalled_robot_is_detected_after_expected_cycles() {
    for &(thr, zeta) in &[(2.0, 0.3), (1.0, 0.2), (4.0, 0.5)] {
        let params = SphParams {
            detector: DetectorParams { threshold: thr, zeta, ..Default::default() },
            ..Default::default()
        };
        let expected = params.detector.stall_cycles();
        assert_eq!(expected, (thr / (1.0 - zeta)).ceil() as u32);
        let mut c = SphController::new(params, 1).unwrap();
        c.record_force_terms(true);
        let robots = [RobotObservation::new(Vector::new(0.2, 0.2), 0.0)];
        let obs = Observation::new(&robots, Targets::Single(Vector::new(50.0, 0.2)));
        let mut out = [Command::default()];
        // Cycle 0 commands V_max; from then on the robot is observed not to move.
        c.step(&obs, &mut out).unwrap();
        assert!((out[0].velocity.norm() - params.v_max).abs() < 1e-5);
        let mut hit = None;
        for k in 1..=20 {
            c.step(&obs, &mut out).unwrap();
            if c.detections() > 0 {
                hit = Some(k);
                break;
            }
        }
        assert_eq!(hit, Some(expected), "I_thr={thr} ζ={zeta}");
        let q = c.effective_centres()[0];
        assert_eq!(c.collision_points(), &[q]);
    }
}

#[test]
fn tracking_error_below_zeta_is_never_detected() {
    let params = SphParams::default();
    let mut c = SphController::new(params, 1).unwrap();
    c.record_force_terms(true);
    let mut p = Vector::new(0.0, 0.0);
    let mut out = [Command::default()];
    for k in 0..10_000 {
        let robots = [RobotObservation::new(p, 0.0)];
        c.step(&Observation::new(&robots, Targets::Single(Vector::new(1.0e4, 0.0))), &mut out).unwrap();
        // The robot achieves only 72 % of its command (a gap of 0.28 V_max < ζ = 0.3).
        p += out[0].velocity * (0.72 * params.period);
        assert_eq!(c.detections(), 0, "false detection at cycle {k}");
    }
    assert!(p.x > 100.0);
}

/// A robot that stays still far from its target (commanded or not: the gap detector is out of
/// reach here) is recorded by the stagnation detector after exactly `cycles` still cycles.
#[test]
fn stagnation_records_a_point_where_a_still_robot_hovers() {
    // A robot held still 0.6 m from its target, with a collision point 0.1 m ahead of it (so
    // the obstacle term acts on it).
    for cycles in [3.0, 10.0, 25.0] {
        let params = stagnation_only(StagnationParams { cycles, held_by_points: None, ..Default::default() });
        let mut c = SphController::new(params, 1).unwrap();
        c.record_force_terms(true);
        let wall = Vector::new(0.32, 0.2);
        c.add_collision_point(wall).unwrap();
        let robots = [RobotObservation::new(Vector::new(0.2, 0.2), 0.3)];
        let obs = Observation::new(&robots, Targets::Single(Vector::new(0.8, 0.2)));
        let hit = cycles_to_first_detection(&mut c, &obs, 40);
        assert_eq!(hit, Some(cycles as u32), "cycles = {cycles}");
        let q = c.effective_centres()[0];
        assert_eq!(c.collision_points(), &[wall, q]);
    }
}

/// The default parameters with the gap detector out of reach (I_thr 10⁹), so that only the
/// stagnation detector `st` can record a point.
fn stagnation_only(st: StagnationParams) -> SphParams {
    SphParams {
        detector: DetectorParams { threshold: 1.0e9, stagnation: Some(st), ..Default::default() },
        // The straight pull of eq. 7: routing would lead the robot round a point ahead.
        route: None,
        ..Default::default()
    }
}

/// Steps `c` on `obs` (cycle 0 has no observed velocity and does not count); the cycle of the
/// first detection within `max` cycles.
fn cycles_to_first_detection(c: &mut SphController, obs: &Observation<'_>, max: u32) -> Option<u32> {
    let mut out = [Command::default()];
    c.step(obs, &mut out).unwrap();
    (1..=max).find(|_| {
        c.step(obs, &mut out).unwrap();
        c.detections() > 0
    })
}

#[test]
fn stagnation_records_nothing_where_no_obstacle_term_acts() {
    // The same still robot in free space (held by, say, its neighbours): no phantom obstacle
    // with `near_points_only` (the default); a point after `cycles` without it.
    for (near_points_only, want) in [(true, None), (false, Some(10))] {
        let params = stagnation_only(StagnationParams {
            near_points_only,
            held_by_points: None,
            ..Default::default()
        });
        let mut c = SphController::new(params, 1).unwrap();
        c.record_force_terms(true);
        let robots = [RobotObservation::new(Vector::new(0.2, 0.2), 0.3)];
        let obs = Observation::new(&robots, Targets::Single(Vector::new(0.8, 0.2)));
        assert_eq!(
            cycles_to_first_detection(&mut c, &obs, 100),
            want,
            "near_points_only = {near_points_only}"
        );
        assert_eq!(c.collision_points().len(), usize::from(want.is_some()));
    }
}

/// `held_by_points`: a still robot records only where the points cancel at least that part of
/// its goal pull. A point 0.3 m ahead barely acts on it; one 0.05 m ahead holds it.
#[test]
fn stagnation_records_only_where_the_points_hold_the_robot() {
    let target = Vector::new(0.8, 0.2);
    let robot = Vector::new(0.2, 0.2);
    for (ahead, held, want) in [(0.3, Some(0.5), false), (0.3, None, true), (0.05, Some(0.5), true)] {
        let params = stagnation_only(StagnationParams { held_by_points: held, ..Default::default() });
        let mut c = SphController::new(params, 1).unwrap();
        c.record_force_terms(true);
        c.add_collision_point(robot + Vector::new(ahead, 0.0)).unwrap();
        let robots = [RobotObservation::new(robot, 0.0)];
        let obs = Observation::new(&robots, Targets::Single(target));
        let mut out = [Command::default()];
        c.step(&obs, &mut out).unwrap();
        let f = c.force_terms().expect("force terms are recorded")[0];
        let share = -f.obstacle.dot(&f.position) / f.position.norm_squared();
        assert!((share >= 0.5) == (ahead < 0.1), "point {ahead} m ahead cancels {share} of f_pos");
        let hit = cycles_to_first_detection(&mut c, &obs, 40).is_some();
        assert_eq!(hit, want, "point {ahead} m ahead, held_by_points {held:?}");
    }
}

/// `crowd_margin`: with one goal, the free radius is at least the radius of the disc the
/// swarm covers at its rest density plus the margin; with per-robot targets it is not.
#[test]
fn the_free_radius_follows_the_swarm_size() {
    let st = StagnationParams::default();
    let (m, rho) = (1.0, 288.0);
    assert_eq!(st.free_radius_for(8, m, rho, true), st.free_radius);
    assert_eq!(st.free_radius_for(16, m, rho, true), st.free_radius);
    let r1000 = st.free_radius_for(1000, m, rho, true);
    let disc = (1000.0 / (std::f32::consts::PI * rho)).sqrt();
    assert!((r1000 - (disc + st.crowd_margin.unwrap())).abs() < 1e-5, "{r1000}");
    assert_eq!(st.free_radius_for(1000, m, rho, false), st.free_radius);
    let fixed = StagnationParams { crowd_margin: None, ..st };
    assert_eq!(fixed.free_radius_for(1000, m, rho, true), st.free_radius);
}

#[test]
fn stagnation_is_silent_near_the_goal_and_for_moving_robots() {
    let params = stagnation_only(StagnationParams::default());
    let free = params.detector.stagnation.unwrap().free_radius;
    // Still, but inside the free radius of its target: the goal state.
    let mut c = SphController::new(params, 1).unwrap();
    c.record_force_terms(true);
    let robots = [RobotObservation::new(Vector::new(0.5, 0.5), 0.0)];
    let obs = Observation::new(&robots, Targets::Single(Vector::new(0.5 + 0.9 * free, 0.5)));
    let mut out = [Command::default()];
    for _ in 0..500 {
        c.step(&obs, &mut out).unwrap();
    }
    assert_eq!(c.detections(), 0);
    // Far from its target and moving at twice the still speed: never recorded.
    let mut c = SphController::new(params, 1).unwrap();
    c.record_force_terms(true);
    let speed = 2.0 * params.detector.stagnation.unwrap().speed;
    let mut p = Vector::new(0.0, 0.0);
    for _ in 0..500 {
        let robots = [RobotObservation::new(p, 0.0)];
        c.step(&Observation::new(&robots, Targets::Single(Vector::new(1.0e4, 0.0))), &mut out).unwrap();
        p.x += speed * params.period;
    }
    assert_eq!(c.detections(), 0);
    // The paper's detector has no stagnation term: a still robot far away is never recorded.
    let paper = SphParams {
        detector: DetectorParams { threshold: 1.0e9, ..Default::default() },
        ..SphParams::paper()
    };
    let mut c = SphController::new(paper, 1).unwrap();
    c.record_force_terms(true);
    let robots = [RobotObservation::new(Vector::new(0.2, 0.2), 0.0)];
    for _ in 0..500 {
        c.step(&Observation::new(&robots, Targets::Single(Vector::new(0.8, 0.2))), &mut out).unwrap();
    }
    assert_eq!(c.detections(), 0);
}

/// f_obs of one robot at `q` with target `goal` and the given points.
fn obstacle_term(params: SphParams, q: Vector, goal: Vector, points: &[Vector]) -> Vector {
    let mut c = SphController::new(params, 1).unwrap();
    c.record_force_terms(true);
    for p in points {
        c.add_collision_point(*p).unwrap();
    }
    let robots = [RobotObservation::new(q - Vector::new(params.drive.offset, 0.0), 0.0)];
    let mut out = [Command::default()];
    c.step(&Observation::new(&robots, Targets::Single(goal)), &mut out).unwrap();
    c.force_terms().expect("force terms are recorded")[0].obstacle
}

#[test]
fn goal_horizon_ignores_points_beyond_the_goal_and_keeps_those_on_the_way() {
    let on = SphParams::default();
    let delta = on.goal_horizon.unwrap();
    let off = SphParams { goal_horizon: None, ..on };
    let q = Vector::new(0.5, 0.5);
    let goal = Vector::new(0.6, 0.5);
    // A point on the way (closer than the goal): the same force with and without.
    let ahead = [Vector::new(0.56, 0.52)];
    let (a_on, a_off) = (obstacle_term(on, q, goal, &ahead), obstacle_term(off, q, goal, &ahead));
    assert!(a_off.norm() > 0.1);
    assert!((a_on - a_off).norm() <= 1e-6 * a_off.norm(), "{a_on:?} vs {a_off:?}");
    // A point beyond the goal by more than δ (e.g. a wall the swarm overshot into): no force.
    let beyond = [Vector::new(0.6 + 1.5 * delta, 0.5)];
    assert!(obstacle_term(off, q, goal, &beyond).norm() > 0.01);
    assert_eq!(obstacle_term(on, q, goal, &beyond), Vector::zeros());
    // In the band: faded linearly, strictly between the two.
    let band = [Vector::new(0.6 + 0.5 * delta, 0.5)];
    let (b_on, b_off) = (obstacle_term(on, q, goal, &band), obstacle_term(off, q, goal, &band));
    let ratio = b_on.norm() / b_off.norm();
    assert!((ratio - 0.5).abs() < 1e-3, "fade {ratio}");
    assert!(b_on.dot(&b_off) > 0.0);
}
