//! The navigation field through the whole SPH controller: a robot whose straight way to the goal
//! crosses revealed points is pulled round them, every other robot keeps eq. 7, and without the
//! option nothing changes.

use sph_core::navigation::NavigationParams;
use sph_core::prelude::*;

/// A wall of collision points at x = 0.6 from y = 0.25 to 0.95, the goal behind it at
/// (1.0, 0.5): the way round the lower end is the shorter one.
fn walled(navigation: Option<NavigationParams>) -> SphController {
    let params = SphParams { navigation, ..SphParams::default() };
    let mut c = SphController::new(params, 1).unwrap();
    for k in 0..36 {
        c.add_collision_point(Vector::new(0.6, 0.25 + 0.02 * k as Real)).unwrap();
    }
    c
}

fn position_term(c: &mut SphController, at: Vector) -> Vector {
    let robots = [RobotObservation::new(at, 0.0)];
    let mut out = [Command::default()];
    c.step(&Observation::new(&robots, Targets::Single(Vector::new(1.0, 0.5))), &mut out).unwrap();
    // The first step has zero velocity state, so the term is K_p times the goal offset.
    c.force_terms()[0].position
}

#[test]
fn a_robot_behind_revealed_points_is_pulled_round_them() {
    // Effective centre 12.5 mm ahead of (0.3, 0.5) at heading 0.
    let at = Vector::new(0.3, 0.5);
    let k_p = SphParams::default().k_p;
    let straight = position_term(&mut walled(None), at);
    assert!(straight.y.abs() < 1e-6 && straight.x > 0.0, "eq. 7 points at the goal: {straight:?}");
    let every_robot = NavigationParams { patience: None, ..NavigationParams::default() };
    let routed = position_term(&mut walled(Some(every_robot)), at);
    // Round the lower end (0.6, 0.25): down and to the right, and longer than the straight way.
    assert!(routed.y < -0.3 * routed.norm(), "pulled round the lower end: {routed:?}");
    assert!(routed.x > 0.0, "{routed:?}");
    let path = routed.norm() / k_p;
    let q = at + Vector::new(0.0125, 0.0);
    let round =
        (Vector::new(0.6, 0.235) - q).norm() + (Vector::new(1.0, 0.5) - Vector::new(0.6, 0.235)).norm();
    assert!((path - round).abs() < 0.08, "path length {path} m against {round} m round the end");
}

#[test]
fn a_robot_with_a_clear_way_keeps_the_straight_pull() {
    // Beside the wall's end, with nothing between it and the goal.
    let at = Vector::new(0.7, 0.2);
    let a = position_term(&mut walled(None), at);
    let b = position_term(&mut walled(Some(NavigationParams { patience: None, ..Default::default() })), at);
    assert_eq!(a, b);
}

/// With the default patience only a robot that has made no progress for 10 s follows the field:
/// a robot held still behind the wall keeps the straight pull for 99 cycles and is routed from
/// the 100th on.
#[test]
fn only_a_robot_stuck_for_the_patience_follows_the_field() {
    let nav = NavigationParams::default();
    assert_eq!(nav.patience, Some(10.0));
    let mut c = walled(Some(nav));
    let robots = [RobotObservation::new(Vector::new(0.3, 0.5), 0.0)];
    let obs = Observation::new(&robots, Targets::Single(Vector::new(1.0, 0.5)));
    let mut out = [Command::default()];
    let mut first_routed = None;
    for cycle in 0..150 {
        c.step(&obs, &mut out).unwrap();
        let t = c.force_terms()[0];
        // Eq. 7 is K_p (q_ref − q) − K_d v; the routed pull turns it downwards.
        if t.position.y < -0.1 && first_routed.is_none() {
            first_routed = Some(cycle);
        }
    }
    assert_eq!(first_routed, Some(100));
}

#[test]
fn navigation_parameters_are_validated_by_name() {
    for (nav, field) in [
        (NavigationParams { cell: 0.0, ..Default::default() }, "navigation.cell"),
        (NavigationParams { penalty: 0.5, ..Default::default() }, "navigation.penalty"),
        (NavigationParams { clearance: Real::NAN, ..Default::default() }, "navigation.clearance"),
        (NavigationParams { rebuild_cycles: 0, ..Default::default() }, "navigation.rebuild_cycles"),
    ] {
        let err =
            SphController::new(SphParams { navigation: Some(nav), ..SphParams::default() }, 4).unwrap_err();
        assert!(err.to_string().contains(field), "{err} should name {field}");
    }
}
