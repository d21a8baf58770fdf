//! Overdrive of the wheel targets against the motor lag (`docs/extensions.md` §10): under the
//! `toio` profile it steadies sph-obs's heading, and no baseline is ever overdriven.

use sph_core::math::{Real, wrap_angle};
use sph_core::registry::ControllerKind;
use sph_sim::{ControllerFactory, ControllerSpec, RobotProfile, Scenario, Trial, TrialOptions, run_trial};

/// One robot on an empty field, driven from the left edge towards a goal 0.8 m away.
const OPEN: &str = r#"
name = "open"
time_limit = 10.0
[field]
width = 1.0
height = 0.5
[start]
min = [0.05, 0.2]
max = [0.1, 0.3]
[goal]
point = [0.9, 0.25]
radius = 0.1
speed_threshold = 0.1
[robots]
count = 1
"#;

/// The largest angle between robot 0's heading and its commanded direction, rad, over cycles
/// 10–30 (1–3 s: after the start, before the goal), while it is commanded above 0.15 m/s.
fn heading_swing(profile: RobotProfile) -> Real {
    let s = Scenario::from_toml_str(OPEN, "open").unwrap();
    let spec = ControllerSpec::for_scenario(ControllerKind::SphObs, &s, "open")
        .unwrap()
        .for_profile(&s, &profile)
        .unwrap();
    let opts = TrialOptions { profile, seed: 3, record_trajectory: false };
    let mut t = Trial::new(&s, spec.build(1, 3).unwrap(), &opts).unwrap();
    let mut worst: Real = 0.0;
    for cycle in 1..=30 {
        t.step();
        let v = t.commands()[0].requested;
        if cycle >= 10 && v.norm() > 0.15 {
            worst = worst.max(wrap_angle(v.y.atan2(v.x) - t.headings()[0]).abs());
        }
    }
    worst
}

#[test]
fn overdrive_steadies_the_heading_under_the_toio_profile() {
    let with = heading_swing(RobotProfile::TOIO);
    let without = heading_swing(RobotProfile { overdrive: false, ..RobotProfile::TOIO });
    let ideal = heading_swing(RobotProfile::IDEAL);
    assert!(with < 0.5 * without, "swing {with} rad with overdrive, {without} rad without");
    assert!(ideal <= with + 1e-6, "ideal {ideal}, toio with overdrive {with}");
}

#[test]
fn baselines_are_never_overdriven_and_sph_obs_is() {
    let s = Scenario::builtin("barricade").unwrap();
    let off = RobotProfile { overdrive: false, ..RobotProfile::TOIO };
    let record = |kind: ControllerKind, profile: RobotProfile| {
        let spec =
            ControllerSpec::for_scenario(kind, &s, "barricade").unwrap().for_profile(&s, &profile).unwrap();
        let mut c = spec.build(s.robots.count, 0).unwrap();
        run_trial(&s, c.as_mut(), &TrialOptions { profile, seed: 0, record_trajectory: false }).unwrap()
    };
    for kind in [ControllerKind::SphObsPaper, ControllerKind::Sph, ControllerKind::Rvo, ControllerKind::Bound]
    {
        assert_eq!(record(kind, RobotProfile::TOIO), record(kind, off), "{kind} changed with overdrive");
    }
    assert_ne!(record(ControllerKind::SphObs, RobotProfile::TOIO), record(ControllerKind::SphObs, off));
    // Under `ideal` there is no motor lag to overdrive against.
    let ideal_off = RobotProfile { overdrive: false, ..RobotProfile::IDEAL };
    assert_eq!(
        record(ControllerKind::SphObs, RobotProfile::IDEAL),
        record(ControllerKind::SphObs, ideal_off)
    );
}
