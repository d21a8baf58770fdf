//! Trials with the stand-in controller: protocol, observation model, contact hand-out.
mod common;

use sph_core::controller::{Command, Controller, Observation};
use sph_core::error::CoreError;
use sph_core::kinematics::DiffDrive;
use sph_core::math::{Real, Vector};
use sph_sim::profile::MAT_UNIT;
use sph_sim::{RobotProfile, Scenario, TrialOptions, run_trial};

fn opts(profile: RobotProfile, seed: u64) -> TrialOptions {
    TrialOptions { profile, seed, record_trajectory: true }
}

#[test]
fn seeker_reaches_the_goal_on_an_empty_field_in_plausible_time() {
    let mut s = Scenario::builtin("entry").unwrap();
    s.obstacles.clear();
    for seed in 0..5 {
        let mut c = common::Seeker::new(8);
        let r = run_trial(&s, &mut c, &opts(RobotProfile::IDEAL, seed)).unwrap();
        assert!(r.success && r.valid, "seed {seed}: {r:?}");
        // 0.6 m at ≤ 0.2 m/s takes ≥ 2.2 s even for the nearest robot; the P law slows down.
        let t = r.time_to_goal_s.unwrap();
        assert!((2.2..8.0).contains(&t), "seed {seed}: {t}");
        assert_eq!(r.sim_time_s, t);
        for p in &r.final_positions {
            assert!(sph_sim::trial::distance(*p, [0.75, 0.45]) <= 0.15);
        }
        // End state: everyone in the disc, slow, the centroid well out of the start square.
        assert_eq!(r.robots_in_goal_final, 8);
        assert!(r.max_goal_excess_final_m <= 0.0 && r.final_max_speed_mps <= 0.1, "{r:?}");
        assert!(r.first_all_in_goal_s.is_some_and(|a| a <= t));
        assert!(r.max_centroid_departure_m > 0.3, "{}", r.max_centroid_departure_m);
        assert!(sph_sim::suite::classify(&r).is_none());
        // Start poses respect the protocol: inside the start square with margins, ≥ 5 cm apart.
        let start = &r.trajectory.as_ref().unwrap()[0];
        for (i, p) in start.iter().enumerate() {
            assert!(
                p[0] >= 0.0725 - 1e-6
                    && p[0] <= 0.2275 + 1e-6
                    && p[1] >= 0.3725 - 1e-6
                    && p[1] <= 0.5275 + 1e-6,
                "{p:?}"
            );
            for q in &start[i + 1..] {
                assert!(sph_sim::trial::distance(*p, *q) >= 0.05 - 1e-6);
            }
        }
    }
}

#[test]
fn barricade_blocks_a_goal_seeker_for_the_whole_time_limit() {
    let s = Scenario::builtin("barricade").unwrap();
    let mut c = common::Seeker::new(8);
    let r = run_trial(&s, &mut c, &opts(RobotProfile::IDEAL, 1)).unwrap();
    assert!(r.valid && !r.success);
    assert!((r.sim_time_s - 100.0).abs() < 1e-9, "{}", r.sim_time_s);
    assert_eq!(r.trajectory.as_ref().unwrap().len(), 1001);
    assert!(r.true_contacts >= 1);
    for p in &r.final_positions {
        assert!(p[0] < 0.44, "a robot got past the wall: {p:?}");
    }
    // The seeker ignores contacts unless it asks for them: no points.
    assert_eq!(r.collision_points_detected, 0);
    // End state, checked against the trajectory: held at the wall (x = 0.44), no one at the
    // goal; the centroid's departure and its drift over the last 10 s (100 cycles).
    let t = r.trajectory.as_ref().unwrap();
    let centroid = |row: &Vec<[f32; 2]>| {
        let n = row.len() as f64;
        [row.iter().map(|p| p[0] as f64).sum::<f64>() / n, row.iter().map(|p| p[1] as f64).sum::<f64>() / n]
    };
    let departure = t
        .iter()
        .map(|row| {
            let c = centroid(row);
            let dx = (0.05 - c[0]).max(c[0] - 0.25).max(0.0);
            let dy = (0.35 - c[1]).max(c[1] - 0.55).max(0.0);
            dx.hypot(dy)
        })
        .fold(0.0, f64::max);
    assert!(
        (r.max_centroid_departure_m - departure).abs() < 1e-5,
        "{} vs {departure}",
        r.max_centroid_departure_m
    );
    let (a, b) = (centroid(&t[t.len() - 101]), centroid(&t[t.len() - 1]));
    assert!((r.centroid_drift_final_m - (b[0] - a[0]).hypot(b[1] - a[1])).abs() < 1e-5);
    assert_eq!(r.robots_in_goal_final, 0);
    assert!(r.first_all_in_goal_s.is_none() && r.max_goal_excess_final_m > 0.1);
    assert_eq!(sph_sim::suite::classify(&r), Some(sph_sim::suite::FailureCause::TimeoutInPocket));
}

#[test]
fn contacts_are_handed_only_to_controllers_that_use_them() {
    let s = Scenario::builtin("barricade").unwrap();
    let mut c = common::Seeker::new(8);
    c.contacts = true;
    let r = run_trial(&s, &mut c, &opts(RobotProfile::IDEAL, 1)).unwrap();
    assert!(r.collision_points_detected > 0);
    // Contact points lie on the wall's face x = 0.44, between y = 0.20 and 0.70.
    for p in &r.collision_points {
        assert!((p[0] - 0.44).abs() < 1e-3 && (0.2 - 1e-3..=0.7 + 1e-3).contains(&p[1]), "{p:?}");
    }
}

/// Records what it observes and stands still.
struct Recorder {
    drive: DiffDrive,
    seen: Vec<(Vector, Real)>,
}

impl Controller for Recorder {
    fn name(&self) -> &'static str {
        "recorder"
    }
    fn robot_count(&self) -> usize {
        8
    }
    fn period(&self) -> Real {
        0.1
    }
    fn drive(&self) -> &DiffDrive {
        &self.drive
    }
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        assert!(obs.contacts.is_none(), "contacts handed to a controller that does not use them");
        self.seen.extend(obs.robots.iter().map(|r| (r.position, r.heading)));
        out.iter_mut().for_each(|c| *c = Command::default());
        Ok(())
    }
    fn reset(&mut self) {}
}

#[test]
fn toio_profile_reports_quantised_poses() {
    let mut s = Scenario::builtin("entry").unwrap();
    s.time_limit = 0.5;
    let mut ideal = Recorder { drive: DiffDrive::TOIO, seen: Vec::new() };
    let r = run_trial(&s, &mut ideal, &opts(RobotProfile::IDEAL, 4)).unwrap();
    let start = &r.trajectory.as_ref().unwrap()[0];
    for (i, p) in start.iter().enumerate() {
        assert_eq!(ideal.seen[i].0, Vector::new(p[0], p[1]), "ideal: exact positions");
    }
    let mut toio = Recorder { drive: DiffDrive::TOIO, seen: Vec::new() };
    run_trial(&s, &mut toio, &opts(RobotProfile::TOIO, 4)).unwrap();
    for ((p, h), (pi, hi)) in toio.seen.iter().zip(&ideal.seen) {
        for v in [p.x, p.y] {
            let u = v / MAT_UNIT;
            assert!((u - u.round()).abs() < 1e-2, "{v} is not a whole mat unit");
        }
        assert!((p - pi).norm() <= MAT_UNIT, "{p:?} vs {pi:?}");
        let deg = h.to_degrees();
        assert!((deg - deg.round()).abs() < 1e-2, "{deg}° is not whole");
        assert!((h - hi).abs() <= 0.6f32.to_radians() || (h - hi).abs() > 6.0);
    }
    // With position noise the readings differ from the noiseless ones.
    let mut noisy = Recorder { drive: DiffDrive::TOIO, seen: Vec::new() };
    run_trial(&s, &mut noisy, &opts(RobotProfile { position_noise: 0.003, ..RobotProfile::TOIO }, 4))
        .unwrap();
    assert!(noisy.seen.iter().zip(&toio.seen).any(|(a, b)| a.0 != b.0));
}

#[test]
fn toio_latency_destabilises_a_small_effective_centre_offset() {
    // The 0.15 s latency of the toio profile against eq. 15's turn rate ω = v_lat / d: with
    // d = 12.5 mm a goal seeker oscillates and never settles, with d = 50 mm it arrives.
    // This documents the model's behaviour for controller tuning (see the crate docs).
    let mut s = Scenario::builtin("entry").unwrap();
    s.obstacles.clear();
    s.time_limit = 20.0;
    let run = |d: Real, profile: RobotProfile| {
        let mut c = common::Seeker::new(8);
        c.drive.offset = d;
        run_trial(&s, &mut c, &opts(profile, 1)).unwrap().success
    };
    // Without latency compensation (the profile's `compensate` off): the raw model.
    let raw = RobotProfile { compensate: false, ..RobotProfile::TOIO };
    assert!(run(0.0125, RobotProfile::IDEAL));
    assert!(run(0.0125, RobotProfile { latency: 0.0, ..raw }), "lag and quantisation alone are benign");
    assert!(!run(0.0125, raw));
    assert!(run(0.05, raw));
    // With the compensator configured from the profile's nominal 0.15 s (the default), the
    // small offset works too: the trial wraps the seeker like any controller.
    assert!(run(0.0125, RobotProfile::TOIO), "compensation did not fix the small offset");
}

#[test]
fn compensation_follows_the_nominal_latency_and_the_scenario_override() {
    let mut s = Scenario::builtin("entry").unwrap();
    s.obstacles.clear();
    s.time_limit = 20.0;
    let run = |s: &Scenario, profile: RobotProfile| {
        let mut c = common::Seeker::new(8);
        run_trial(s, &mut c, &opts(profile, 1)).unwrap().success
    };
    // A nominal latency of 0 is no compensation: the raw failure again.
    assert!(!run(&s, RobotProfile { nominal_latency: 0.0, ..RobotProfile::TOIO }));
    // The scenario can switch it off, or set the nominal latency.
    let mut off = s.clone();
    off.robots.compensate = Some(false);
    assert!(!run(&off, RobotProfile::TOIO));
    let mut set = s.clone();
    set.robots.nominal_latency = Some(0.15);
    assert!(run(&set, RobotProfile { nominal_latency: 0.0, ..RobotProfile::TOIO }));
    // An invalid nominal latency is an error, not a silent default.
    let mut c = common::Seeker::new(8);
    let bad = RobotProfile { nominal_latency: Real::NAN, ..RobotProfile::TOIO };
    assert!(run_trial(&s, &mut c, &opts(bad, 1)).is_err());
    set.robots.nominal_latency = Some(-0.1);
    assert!(set.validate("test").is_err());
}

#[test]
fn compensated_sph_obs_makes_almost_no_false_detections_in_free_space_under_toio() {
    use sph_core::registry::ControllerKind;
    use sph_sim::ControllerFactory;
    let mut s = Scenario::builtin("entry").unwrap();
    s.obstacles.clear();
    s.time_limit = 30.0;
    let spec = sph_sim::ControllerSpec::for_scenario(ControllerKind::SphObs, &s, "entry").unwrap();
    let (mut with, mut raw) = (0, 0);
    for seed in 0..4 {
        let mut c = spec.build(8, seed).unwrap();
        let r = run_trial(&s, c.as_mut(), &opts(RobotProfile::TOIO, seed)).unwrap();
        assert!(r.valid && r.success, "seed {seed}: {:?}", r.invalid_reason);
        assert_eq!(r.true_contacts, 0, "seed {seed}: touched a wall");
        // Measured: 3, 4, 1, 6 points (ideal profile: 0; the residue is what the detector's
        // thresholds make of toio's speed quantisation, dead zone and motor lag).
        assert!(r.collision_points_detected <= 8, "seed {seed}: false detections {:?}", r.collision_points);
        with += r.collision_points_detected;
        let mut c = spec.build(8, seed).unwrap();
        let raw_profile = RobotProfile { compensate: false, ..RobotProfile::TOIO };
        raw += run_trial(&s, c.as_mut(), &opts(raw_profile, seed)).unwrap().collision_points_detected;
    }
    // The same runs without compensation detect hundreds of phantom points (measured 981 over
    // the four trials; ≈ 2,800 per trial before routing led robots round them): the test can
    // fail.
    assert!(raw > 500 && with * 100 < raw, "with compensation {with}, without {raw}");
}

/// Shows each cycle what it is shown, commanding a wiggly path (no goal).
struct Wiggler {
    drive: DiffDrive,
    k: usize,
    seen: Vec<Vector>,
}

impl Controller for Wiggler {
    fn name(&self) -> &'static str {
        "wiggler"
    }
    fn robot_count(&self) -> usize {
        1
    }
    fn period(&self) -> Real {
        0.1
    }
    fn drive(&self) -> &DiffDrive {
        &self.drive
    }
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        self.seen.push(obs.robots[0].position);
        let t = self.k as Real * 0.1;
        self.k += 1;
        let v = Vector::new(0.12 + 0.05 * (1.3 * t).cos(), 0.1 * (0.9 * t).sin());
        out[0] = self.drive.command(obs.robots[0].heading, v);
        Ok(())
    }
    fn reset(&mut self) {}
}

#[test]
fn predicted_poses_match_where_the_simulated_robot_is_when_the_command_acts() {
    // Latency of two whole cycles, so the true pose at that time is in the trajectory.
    let mut s = Scenario::builtin("entry").unwrap();
    s.obstacles.clear();
    s.robots.count = 1;
    s.time_limit = 3.0;
    let lat = RobotProfile { latency: 0.2, nominal_latency: 0.2, ..RobotProfile::TOIO };
    let err = |profile: RobotProfile| {
        let mut c = Wiggler { drive: DiffDrive::TOIO, k: 0, seen: Vec::new() };
        let r = run_trial(&s, &mut c, &opts(profile, 3)).unwrap();
        let traj = r.trajectory.unwrap();
        (5..c.seen.len() - 2)
            .map(|k| sph_sim::trial::distance([c.seen[k].x, c.seen[k].y], traj[k + 2][0]))
            .fold(0.0, Real::max)
    };
    let (with, without) = (err(lat), err(RobotProfile { compensate: false, ..lat }));
    // Uncompensated, the controller sees a pose 0.2 s (≈ 3 cm) old; compensated, only mat
    // quantisation, speed quantisation and the simulator's motor discretisation remain.
    assert!(without > 0.02, "{without}");
    assert!(with < 0.004, "prediction error {with} m (uncompensated {without} m)");
}

#[test]
#[ignore = "survey of the registry controllers; run with --ignored --nocapture"]
fn survey_registry_controllers() {
    use sph_core::registry::ControllerKind;
    use sph_sim::ControllerFactory;
    for prof in [RobotProfile::IDEAL, RobotProfile::TOIO] {
        for field in sph_sim::scenario::TABLE_I_FIELDS {
            let s = Scenario::builtin(field).unwrap();
            for kind in ControllerKind::ALL {
                let spec = sph_sim::ControllerSpec::for_scenario(kind, &s, field).unwrap();
                let mut succ = 0;
                for seed in 0..4 {
                    let mut c = spec.build(8, seed).unwrap();
                    let r = run_trial(&s, c.as_mut(), &opts(prof, seed)).unwrap();
                    succ += r.success as usize;
                }
                eprintln!("{:?} {field:14} {kind:14} {succ}/4", prof.name);
            }
        }
    }
}
