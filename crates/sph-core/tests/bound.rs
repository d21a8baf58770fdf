//! The Bound baseline: bouncing off a kinematic wall, reproducibility, plain seeking.

use sph_core::bound::{BoundController, BoundMode, BoundParams};
use sph_core::prelude::*;

const WALL_X: Real = 0.5;

/// A robot (cap radius 0.0225) moves holonomically by its achieved command; a wall at
/// x = 0.5 stops it and reports the contact (point on the wall, normal −x).
fn run(seed: u64, cycles: usize) -> (Vec<Vector>, Vec<BoundMode>, Vec<bool>) {
    let params = BoundParams::default();
    let mut c = BoundController::new(params, 1, seed).unwrap();
    let mut body = Vector::new(0.2, 0.45);
    let heading = 0.0;
    let goal = Vector::new(0.8, 0.45);
    let mut out = [Command::default()];
    let (mut path, mut modes, mut touch) = (Vec::new(), Vec::new(), Vec::new());
    let mut contact: [Option<Contact>; 1] = [None];
    for _ in 0..cycles {
        let robots = [RobotObservation::new(body, heading)];
        c.step(&Observation::new(&robots, Targets::Single(goal)).with_contacts(&contact), &mut out).unwrap();
        modes.push(c.modes().next().unwrap());
        // Holonomic kinematics of the body (the test is about the decision logic).
        body += out[0].velocity * params.period;
        let r = 0.0225;
        contact[0] = None;
        if body.x + r >= WALL_X {
            body.x = WALL_X - r;
            contact[0] = Some(Contact { point: Vector::new(WALL_X, body.y), normal: Vector::new(-1.0, 0.0) });
        }
        touch.push(contact[0].is_some());
        path.push(body);
    }
    (path, modes, touch)
}

#[test]
fn bounces_away_for_the_bounce_time_then_seeks_again() {
    let p = BoundParams::default();
    let (path, modes, touch) = run(7, 200);
    let first = touch.iter().position(|&t| t).expect("never reached the wall");
    // The cycle after the contact is reported, the robot is bouncing, away from the wall.
    let k = first + 1;
    let BoundMode::Bounce { velocity, .. } = modes[k] else { panic!("not bouncing at {k}: {:?}", modes[k]) };
    assert!(velocity.x < 0.0, "bounce towards the wall: {velocity:?}");
    assert!((velocity.norm() - p.v_max).abs() < 1e-5);
    // Within δ_max of the mirror direction (−x).
    assert!(velocity.y.abs() / velocity.norm() <= (p.bounce_angle).sin() + 1e-5);
    let n_bounce = (p.bounce_time / p.period).round() as usize;
    // The bounce velocity is applied for exactly T_b (n_bounce cycles); the mode reported
    // after the last of them is already Seek.
    for j in k..k + n_bounce {
        assert!(path[j].x < path[j - 1].x, "moves away from the wall at cycle {j}");
    }
    for (j, m) in modes.iter().enumerate().take(k + n_bounce - 1).skip(k) {
        assert!(matches!(m, BoundMode::Bounce { .. }), "cycle {j}: {m:?}");
    }
    assert_eq!(modes[k + n_bounce - 1], BoundMode::Seek, "seeks again after {n_bounce} cycles");
    assert!(path[k + n_bounce].x > path[k + n_bounce - 1].x, "heads for the goal again");
    // ... and comes back to the wall: the loop of a flat barricade.
    assert!(touch[k + n_bounce..].iter().any(|&t| t));
}

#[test]
fn same_seed_same_path_other_seed_other_path() {
    let (a, _, _) = run(11, 150);
    let (b, _, _) = run(11, 150);
    let (c, _, _) = run(12, 150);
    assert!(a.iter().zip(&b).all(|(x, y)| x.x.to_bits() == y.x.to_bits() && x.y.to_bits() == y.y.to_bits()));
    assert!(a.iter().zip(&c).any(|(x, y)| (x - y).norm() > 1e-3));
}

#[test]
fn without_contact_it_is_a_plain_goal_seeker() {
    let p = BoundParams::default();
    let mut c = BoundController::new(p, 2, 0).unwrap();
    let robots = [
        RobotObservation::new(Vector::new(0.1, 0.1), 0.3),
        RobotObservation::new(Vector::new(0.75, 0.5), -1.0),
    ];
    let goal = Vector::new(0.75, 0.45);
    let mut out = [Command::default(); 2];
    c.step(&Observation::new(&robots, Targets::Single(goal)).with_contacts(&[None, None]), &mut out).unwrap();
    for (r, o) in robots.iter().zip(&out) {
        let q = p.drive.effective_centre(r.position, r.heading);
        let want = (goal - q) * p.k_p;
        let want = if want.norm() > p.v_max { want * (p.v_max / want.norm()) } else { want };
        assert!((o.requested - want).norm() < 1e-6, "{:?} vs {want:?}", o.requested);
    }
    assert_eq!(c.bounces(), 0);
    // Neighbours do not interact: robot 0's command is the same when alone.
    let mut alone = BoundController::new(p, 1, 0).unwrap();
    let mut o1 = [Command::default()];
    alone.step(&Observation::new(&robots[..1], Targets::Single(goal)), &mut o1).unwrap();
    assert_eq!(o1[0], out[0]);
}

#[test]
fn detector_as_contact_source_bounces_a_stalled_robot() {
    let p = BoundParams { contacts: sph_core::bound::ContactSource::Detector, ..BoundParams::default() };
    let mut c = BoundController::new(p, 1, 3).unwrap();
    assert!(!c.uses_contacts());
    let robots = [RobotObservation::new(Vector::new(0.2, 0.2), 0.0)];
    let mut out = [Command::default()];
    for _ in 0..10 {
        c.step(&Observation::new(&robots, Targets::Single(Vector::new(0.9, 0.2))), &mut out).unwrap();
    }
    assert!(c.bounces() >= 1);
}

#[test]
fn invalid_parameters_are_rejected_by_name() {
    let e = BoundController::new(BoundParams { bounce_time: -1.0, ..Default::default() }, 1, 0).unwrap_err();
    assert!(matches!(e, CoreError::InvalidParameter { field: "bounce_time", .. }), "{e}");
    let e = BoundController::new(BoundParams { bounce_angle: 4.0, ..Default::default() }, 1, 0).unwrap_err();
    assert!(matches!(e, CoreError::InvalidParameter { field: "bounce_angle", .. }), "{e}");
}
