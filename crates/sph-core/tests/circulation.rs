//! The circulation extension (`SphParams::circulation`, docs/extensions.md §5.3): a robot
//! whose obstacle term opposes its goal pull is turned along the inferred wall.

use sph_core::prelude::*;
use sph_core::sph::{CirculationParams, ForceTerms};

/// One robot at effective centre `q` (heading 0, still) with the goal at `goal` and collision
/// points `points`; the force terms of its second step (the first engages it).
fn terms(params: SphParams, q: Vector, goal: Vector, points: &[Vector]) -> ForceTerms {
    let robots = [RobotObservation::new(q - Vector::new(params.drive.offset, 0.0), 0.0)];
    let mut c = SphController::new(params, 1).unwrap();
    c.record_force_terms(true);
    for &p in points {
        c.add_collision_point(p).unwrap();
    }
    let mut out = [Command::default()];
    for _ in 0..2 {
        c.step(&Observation::new(&robots, Targets::Single(goal)), &mut out).unwrap();
    }
    c.force_terms().expect("force terms are recorded")[0]
}

/// A vertical line of points at x = 0.05 m, y ∈ [−0.1, 0.1] m (a wall between the robot at
/// the origin and a goal on the +x side), shifted up by `dy`.
fn wall(dy: Real) -> Vec<Vector> {
    (-10..=10).map(|k| Vector::new(0.05, k as Real * 0.01 + dy)).collect()
}

fn with(c: CirculationParams) -> SphParams {
    SphParams { circulation: Some(c), ..SphParams::default() }
}

#[test]
fn off_by_default_and_in_the_paper() {
    for p in [SphParams::default(), SphParams::paper()] {
        assert!(p.circulation.is_none());
        let t = terms(p, Vector::zeros(), Vector::new(0.5, 0.0), &wall(0.0));
        assert_eq!(t.circulation, Vector::zeros());
    }
}

#[test]
fn head_on_the_term_is_a_quarter_turn_of_f_obs() {
    let c = CirculationParams { choose_side: false, on_detection: false, ..CirculationParams::default() };
    let t = terms(with(c), Vector::zeros(), Vector::new(0.5, 0.0), &wall(0.0));
    let f = t.obstacle;
    assert!(f.x < -0.1 && f.y.abs() < 1e-3 * f.x.abs(), "f_obs {f:?} should point back from the wall");
    // Head on (f_obs exactly against the goal), weight 1: β · R_cw(f_obs) = (f.y, −f.x).
    let expected = Vector::new(f.y, -f.x) * c.gain;
    assert!((t.circulation - expected).norm() < 1e-4 * f.norm(), "{:?} against {expected:?}", t.circulation);
    // Clockwise from a push towards −x is +y.
    assert!(t.circulation.y > 0.0);
}

#[test]
fn choose_side_turns_towards_the_shorter_way_round() {
    let c = CirculationParams { choose_side: true, on_detection: false, ..CirculationParams::default() };
    // The wall reaches farther below the robot than above it (shifted down): f_obs leans up,
    // and the tangent that leans towards the goal runs up, round the wall's nearer end.
    let t = terms(with(c), Vector::zeros(), Vector::new(0.5, 0.0), &wall(-0.04));
    assert!(t.obstacle.y > 0.0, "f_obs {:?}", t.obstacle);
    assert!(t.circulation.y > 0.0 && t.circulation.x > 0.0, "{:?}", t.circulation);
    // Mirrored: down.
    let t = terms(with(c), Vector::zeros(), Vector::new(0.5, 0.0), &wall(0.04));
    assert!(t.circulation.y < 0.0 && t.circulation.x > 0.0, "{:?}", t.circulation);
}

#[test]
fn nothing_where_the_points_do_not_oppose_the_goal() {
    let c = CirculationParams { choose_side: false, on_detection: false, ..CirculationParams::default() };
    // Goal on the robot's side of the wall (−x): f_obs helps the goal pull.
    let t = terms(with(c), Vector::zeros(), Vector::new(-0.5, 0.0), &wall(0.0));
    assert!(t.obstacle.norm() > 0.1);
    assert_eq!(t.circulation, Vector::zeros());
}

#[test]
fn on_detection_waits_for_the_robots_own_point() {
    // A still robot commanded nowhere records nothing in two steps: with `on_detection` it is
    // not engaged however the points lie.
    let c = CirculationParams { choose_side: false, on_detection: true, ..CirculationParams::default() };
    let t = terms(with(c), Vector::zeros(), Vector::new(0.5, 0.0), &wall(0.0));
    assert!(t.obstacle.norm() > 0.1);
    assert_eq!(t.circulation, Vector::zeros());
}

#[test]
fn negative_gain_is_refused_by_name() {
    let p = with(CirculationParams { gain: -1.0, ..CirculationParams::default() });
    let e = SphController::new(p, 1).unwrap_err();
    assert!(matches!(e, CoreError::InvalidParameter { field: "circulation.gain", .. }), "{e:?}");
}
