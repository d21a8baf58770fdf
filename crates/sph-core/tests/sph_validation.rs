//! Input and parameter validation of the SPH controller: degenerate and non-finite input,
//! parameters rejected by name, the paper and default sets, and property tests on random
//! input.

use proptest::prelude::*;
use sph_core::detector::{ClearingParams, DetectorParams, GapMeasure, StagnationParams};
use sph_core::prelude::*;

fn all_finite(out: &[Command]) -> bool {
    out.iter().all(|c| {
        [
            c.velocity.x,
            c.velocity.y,
            c.requested.x,
            c.requested.y,
            c.forward,
            c.angular,
            c.wheels.left,
            c.wheels.right,
        ]
        .iter()
        .all(|x| x.is_finite())
    })
}

fn run_cycles(params: SphParams, robots: &[RobotObservation], goal: Vector, cycles: usize) -> Vec<Command> {
    let mut c = SphController::new(params, robots.len()).unwrap();
    c.record_force_terms(true);
    let mut out = vec![Command::default(); robots.len()];
    for _ in 0..cycles {
        c.step(&Observation::new(robots, Targets::Single(goal)), &mut out).unwrap();
        assert!(all_finite(&out), "{out:?}");
        assert!(
            c.force_terms()
                .expect("force terms are recorded")
                .iter()
                .all(|t| t.total().x.is_finite() && t.total().y.is_finite())
        );
    }
    out
}

#[test]
fn degenerate_cases_give_finite_commands() {
    let p = SphParams::default();
    // Coincident robots, same heading.
    let same = vec![RobotObservation::new(Vector::new(0.3, 0.3), 0.5); 4];
    run_cycles(p, &same, Vector::new(0.7, 0.3), 10);
    // One robot alone; an empty swarm.
    run_cycles(p, &same[..1], Vector::new(0.7, 0.3), 10);
    assert!(run_cycles(p, &[], Vector::new(0.7, 0.3), 3).is_empty());
    // A robot standing exactly on a collision point.
    let mut c = SphController::new(p, 1).unwrap();
    let r = [RobotObservation::new(Vector::new(0.3, 0.3), 0.0)];
    let q = p.drive.effective_centre(r[0].position, 0.0);
    c.add_collision_point(q).unwrap();
    c.add_collision_point(q + Vector::new(1e-4, 0.0)).unwrap();
    let mut out = [Command::default()];
    c.step(&Observation::new(&r, Targets::Single(Vector::new(0.7, 0.3))), &mut out).unwrap();
    assert!(all_finite(&out));
    // Robots far outside any field.
    let far = [
        RobotObservation::new(Vector::new(1.0e5, -3.0e4), 0.0),
        RobotObservation::new(Vector::new(-2.0e6, 1.0e6), 2.0),
    ];
    let out = run_cycles(p, &far, Vector::new(0.7, 0.3), 5);
    // Still heading for the goal at full speed.
    for (o, r) in out.iter().zip(&far) {
        assert!((o.requested.norm() - p.v_max).abs() < 1e-4);
        assert!(o.requested.dot(&(Vector::new(0.7, 0.3) - r.position)) > 0.0);
    }
}

#[test]
fn non_finite_input_is_an_error_and_leaves_state_unchanged() {
    let mut c = SphController::new(SphParams::default(), 2).unwrap();
    let mut out = [Command::default(); 2];
    let good = [
        RobotObservation::new(Vector::new(0.1, 0.1), 0.0),
        RobotObservation::new(Vector::new(0.2, 0.1), 0.0),
    ];
    c.step(&Observation::new(&good, Targets::Single(Vector::new(0.7, 0.3))), &mut out).unwrap();
    let before = c.velocities().to_vec();
    let bad = [RobotObservation::new(Vector::new(Real::NAN, 0.1), 0.0), good[1]];
    let e = c.step(&Observation::new(&bad, Targets::Single(Vector::new(0.7, 0.3))), &mut out).unwrap_err();
    assert!(matches!(e, CoreError::NonFiniteInput { what: "position", index: 0, .. }), "{e}");
    let e = c
        .step(&Observation::new(&good, Targets::Single(Vector::new(0.7, Real::INFINITY))), &mut out)
        .unwrap_err();
    assert!(matches!(e, CoreError::NonFiniteInput { what: "goal", .. }), "{e}");
    let bad_h = [good[0], RobotObservation::new(Vector::new(0.2, 0.1), Real::NAN)];
    let e = c.step(&Observation::new(&bad_h, Targets::Single(Vector::zeros())), &mut out).unwrap_err();
    assert!(matches!(e, CoreError::NonFiniteInput { what: "heading", index: 1, .. }), "{e}");
    let e = c.step(&Observation::new(&good[..1], Targets::Single(Vector::zeros())), &mut out).unwrap_err();
    assert!(matches!(e, CoreError::LengthMismatch { what: "robots", got: 1, expected: 2 }), "{e}");
    assert_eq!(c.velocities(), &before[..]);
}

#[test]
fn invalid_parameters_are_rejected_by_name() {
    let cases: Vec<(SphParams, &str)> = vec![
        (SphParams { h: -0.1, ..Default::default() }, "h"),
        (SphParams { h: Real::NAN, ..Default::default() }, "h"),
        (SphParams { v_max: 0.0, ..Default::default() }, "v_max"),
        (SphParams { stiffness: Real::INFINITY, ..Default::default() }, "stiffness"),
        (SphParams { k_d: 30.0, ..Default::default() }, "k_d"),
        (SphParams { h_obs: Some(0.0), ..Default::default() }, "h_obs"),
        (
            SphParams { drive: DiffDrive { tread: -1.0, ..DiffDrive::TOIO }, ..Default::default() },
            "drive.tread",
        ),
        (
            SphParams { detector: DetectorParams { zeta: 1.0, ..Default::default() }, ..Default::default() },
            "detector.zeta",
        ),
    ];
    for (p, field) in cases {
        match SphController::new(p, 3) {
            Err(CoreError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidParameter, got {other:?}"),
        }
    }
    assert!(SphParams::default().validate().is_ok());
    assert!(SphParams::paper().validate().is_ok());
}

#[test]
fn paper_and_default_differ_exactly_by_the_extensions() {
    let d = SphParams::default();
    let p = SphParams::paper();
    assert_eq!(p.goal_horizon, None);
    assert_eq!(p.detector.stagnation, None);
    assert_eq!(p.detector.gap, GapMeasure::Speed);
    assert_eq!(p.detector, DetectorParams::default());
    assert_eq!(p.repulsion_density, None);
    assert_eq!(p.settle, None);
    assert_eq!(p.route, None);
    assert!(!p.overdrive);
    let with_ext = SphParams {
        goal_horizon: Some(0.05),
        repulsion_density: Some(39.0),
        settle: Some(sph_core::sph::SettleParams::default()),
        route: Some(sph_core::sph::RouteParams::default()),
        overdrive: true,
        detector: DetectorParams {
            gap: GapMeasure::Velocity,
            jam_guard: Some(0.075),
            stagnation: Some(StagnationParams::default()),
            clearing: Some(ClearingParams::default()),
            ..p.detector
        },
        ..p
    };
    assert_eq!(with_ext, d);
    // The plain SPH baseline has no detector, so no extension acts in it.
    assert!(!d.without_detection().detector.enabled && !d.without_detection().overdrive);
}

#[test]
fn extension_parameters_are_validated_by_name() {
    let cases: Vec<(SphParams, &str)> = vec![
        (SphParams { goal_horizon: Some(0.0), ..Default::default() }, "goal_horizon"),
        (SphParams { goal_horizon: Some(Real::NAN), ..Default::default() }, "goal_horizon"),
        (
            SphParams {
                detector: DetectorParams {
                    stagnation: Some(StagnationParams { speed: 0.0, ..Default::default() }),
                    ..Default::default()
                },
                ..Default::default()
            },
            "detector.stagnation.speed",
        ),
        (
            SphParams {
                detector: DetectorParams {
                    stagnation: Some(StagnationParams { cycles: -1.0, ..Default::default() }),
                    ..Default::default()
                },
                ..Default::default()
            },
            "detector.stagnation.cycles",
        ),
        (
            SphParams {
                detector: DetectorParams {
                    stagnation: Some(StagnationParams { free_radius: Real::INFINITY, ..Default::default() }),
                    ..Default::default()
                },
                ..Default::default()
            },
            "detector.stagnation.free_radius",
        ),
    ];
    for (p, field) in cases {
        match SphController::new(p, 3) {
            Err(CoreError::InvalidParameter { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected InvalidParameter, got {other:?}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn prop_commands_are_finite_and_bounded(
        pts in prop::collection::vec((-3.0f32..3.0, -3.0f32..3.0, -4.0f32..4.0), 0..40),
        dup in 0usize..5,
        goal in (-2.0f32..2.0, -2.0f32..2.0),
    ) {
        let params = SphParams::default();
        let mut robots: Vec<RobotObservation> =
            pts.iter().map(|&(x, y, h)| RobotObservation::new(Vector::new(x, y), h)).collect();
        // Force some exact coincidences.
        for k in 0..dup.min(robots.len()) {
            robots[k] = robots[0];
        }
        let mut c = SphController::new(params, robots.len()).unwrap();
        let mut out = vec![Command::default(); robots.len()];
        for cyc in 0..4 {
            c.step(&Observation::new(&robots, Targets::Single(Vector::new(goal.0, goal.1))), &mut out).unwrap();
            prop_assert!(all_finite(&out));
            for o in &out {
                prop_assert!(o.requested.norm() <= params.v_max * (1.0 + 1e-5));
                prop_assert!(o.wheels.left.abs() <= params.drive.max_wheel_speed * (1.0 + 1e-5));
                prop_assert!(o.wheels.right.abs() <= params.drive.max_wheel_speed * (1.0 + 1e-5));
            }
            // Robots do not move: detections will place points on top of them.
            if cyc == 1 {
                for r in robots.iter().take(3) {
                    c.add_collision_point(params.drive.effective_centre(r.position, r.heading)).unwrap();
                }
            }
        }
    }

    #[test]
    fn prop_non_finite_positions_are_errors(i in 0usize..5, which in 0usize..3) {
        let bad = [Real::NAN, Real::INFINITY, Real::NEG_INFINITY][which];
        let mut robots = vec![RobotObservation::new(Vector::new(0.1, 0.2), 0.0); 5];
        robots[i].position.y = bad;
        let mut c = SphController::new(SphParams::default(), 5).unwrap();
        let mut out = vec![Command::default(); 5];
        let r = c.step(&Observation::new(&robots, Targets::Single(Vector::zeros())), &mut out);
        let is_position_error = matches!(r, Err(CoreError::NonFiniteInput { what: "position", index, .. }) if index == i);
        prop_assert!(is_position_error);
    }
}
