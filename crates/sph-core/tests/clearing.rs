//! Free-space clearing (`DetectorParams::clearing`): a gap point is forgotten once a robot's
//! body covers the place its obstacle would be (its witness); a wall's point, whose witness
//! lies behind the wall, stays; stagnation points are never cleared.

use sph_core::detector::{ClearingParams, DetectorParams, StagnationParams};
use sph_core::prelude::*;

const BODY: Vector = Vector::new(0.2, 0.2);
const TARGET: Vector = Vector::new(5.0, 0.2);

/// The default parameters with clearing at `depth`.
fn params(depth: Real) -> SphParams {
    let d = SphParams::default();
    SphParams { detector: DetectorParams { clearing: Some(ClearingParams { depth }), ..d.detector }, ..d }
}

/// Robot 0 stalls at `BODY` facing +x towards `TARGET` (a wall ahead of it) until it records
/// one gap point; robot 1 is inactive. Returns the controller.
fn stalled_pair(p: SphParams) -> SphController {
    let mut c = SphController::new(p, 2).unwrap();
    let robots = [RobotObservation::new(BODY, 0.0), RobotObservation::new(Vector::new(3.0, 3.0), 0.0)];
    let active = [true, false];
    let obs = Observation::new(&robots, Targets::Single(TARGET)).with_active(&active);
    let mut out = [Command::default(); 2];
    for _ in 0..20 {
        c.step(&obs, &mut out).unwrap();
        if c.detections() > 0 {
            break;
        }
    }
    assert_eq!(c.collision_points().len(), 1, "the stall records one point");
    c
}

/// One step with robot 0 still at `BODY` and robot 1 active at `at`.
fn step_with_second_robot(c: &mut SphController, at: Vector) {
    let robots = [RobotObservation::new(BODY, 0.0), RobotObservation::new(at, 0.0)];
    let mut out = [Command::default(); 2];
    c.step(&Observation::new(&robots, Targets::Single(TARGET)), &mut out).unwrap();
}

#[test]
fn a_stall_records_its_witness_behind_the_contact() {
    let p = params(0.01);
    let c = stalled_pair(p);
    let m = c.memory();
    let w = m.witnesses()[0].expect("a gap point has a witness");
    // The robot commanded +x and did not move: the witness is r + depth ahead of its body.
    let want = BODY + Vector::new(p.robot_radius + 0.01, 0.0);
    assert!((w - want).norm() < 1e-4, "witness {w:?}, expected {want:?}");
    assert_eq!(m.witnessed(), 1);
}

#[test]
fn a_body_over_the_witness_clears_the_point_and_one_beside_it_does_not() {
    let p = params(0.01);
    let r = p.robot_radius;
    let mut c = stalled_pair(p);
    let w = c.memory().witnesses()[0].unwrap();
    // A second robot whose body centre is just outside r of the witness: the point stays.
    step_with_second_robot(&mut c, w + Vector::new(0.0, r + 0.001));
    assert_eq!(c.collision_points().len(), 1);
    assert_eq!(c.cleared_points(), 0);
    // The same robot moved so that its body covers the witness: the point is forgotten.
    step_with_second_robot(&mut c, w + Vector::new(0.0, r - 0.002));
    assert_eq!(c.collision_points().len(), 0);
    assert_eq!(c.cleared_points(), 1);
    assert_eq!(c.memory().witnessed(), 0);
}

#[test]
fn without_clearing_the_point_stays() {
    let d = SphParams::default();
    assert_eq!(d.detector.clearing, Some(ClearingParams { depth: 0.0225 }));
    let d = SphParams { detector: DetectorParams { clearing: None, ..d.detector }, ..d };
    let mut c = stalled_pair(d);
    assert_eq!(c.memory().witnesses(), &[None]);
    step_with_second_robot(&mut c, BODY + Vector::new(0.03, 0.0));
    assert_eq!(c.collision_points().len(), 1);
    assert_eq!(c.cleared_points(), 0);
}

#[test]
fn a_robot_at_the_wall_does_not_clear_the_wall_point() {
    // The stalled robot itself, and a robot beside it touching the same wall (body centre on
    // the line x = BODY.x, one cap diameter up): neither reaches the witness behind the wall.
    let p = params(0.004);
    let mut c = stalled_pair(p);
    for k in 0..20 {
        step_with_second_robot(&mut c, BODY + Vector::new(0.0, 2.0 * p.robot_radius + 0.0001 * k as Real));
    }
    assert!(!c.collision_points().is_empty());
    assert_eq!(c.cleared_points(), 0);
}

#[test]
fn stagnation_points_are_never_cleared() {
    // Only the stagnation detector can record (I_thr 10⁹), and a hand-placed point 0.12 m ahead
    // opens its gate; the robot hovers on its own virtual point, which stays.
    let d = SphParams::default();
    let p = SphParams {
        detector: DetectorParams {
            threshold: 1.0e9,
            // Any non-zero f_obs opens the gate here: this test is about clearing.
            stagnation: Some(StagnationParams { held_by_points: None, ..Default::default() }),
            clearing: Some(ClearingParams::default()),
            ..d.detector
        },
        ..d
    };
    let mut c = SphController::new(p, 1).unwrap();
    c.add_collision_point(BODY + Vector::new(0.12, 0.0)).unwrap();
    let robots = [RobotObservation::new(BODY, 0.0)];
    let obs = Observation::new(&robots, Targets::Single(TARGET));
    let mut out = [Command::default()];
    for _ in 0..100 {
        c.step(&obs, &mut out).unwrap();
    }
    assert!(c.detections() >= 5, "stagnation points recorded: {}", c.detections());
    assert_eq!(c.collision_points().len() as u64, 1 + c.detections());
    assert_eq!(c.cleared_points(), 0);
}

#[test]
fn clearing_depth_is_validated_by_name() {
    let p = params(-0.01);
    match SphController::new(p, 1) {
        Err(CoreError::InvalidParameter { field, .. }) => assert_eq!(field, "detector.clearing.depth"),
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

/// With per-robot targets, robot 0 stalls against a wall with robot 1 beside it and a little
/// ahead (0.060 m away, 66° off robot 0's missed motion: within the jam guard's reach and the
/// neighbour guard's half plane, outside the jam guard's ±60° cone; the two robots' repulsion
/// turns their commands apart, so a neighbour nearer 90° falls out of the half plane). With clearing on, robot 0 still detects the wall: points appear
/// in front of it. Without clearing the neighbour guard drops its detections; robot 1, with no
/// neighbour ahead, records its own either way.
#[test]
fn with_clearing_a_robot_beside_a_neighbour_still_detects_the_wall() {
    let beside = Vector::new(0.025, 0.055);
    // Points in front of robot 0 (below the midline between the two), and in front of robot 1.
    let points = |clearing: Option<ClearingParams>| {
        let d = SphParams::default();
        let p = SphParams { detector: DetectorParams { clearing, ..d.detector }, ..d };
        let mut c = SphController::new(p, 2).unwrap();
        let robots = [RobotObservation::new(BODY, 0.0), RobotObservation::new(BODY + beside, 0.0)];
        let targets = [TARGET, TARGET + beside];
        let obs = Observation::new(&robots, Targets::PerRobot(&targets));
        let mut out = [Command::default(); 2];
        for _ in 0..20 {
            c.step(&obs, &mut out).unwrap();
        }
        let mid = BODY.y + 0.5 * beside.y;
        let own = c.collision_points().iter().filter(|q| q.y < mid).count();
        (own, c.collision_points().len() - own)
    };
    let (own, other) = points(Some(ClearingParams::default()));
    assert!(own > 0 && other > 0, "with clearing: {own} and {other}");
    let (own, other) = points(None);
    assert!(own == 0 && other > 0, "without clearing: {own} and {other}");
}
