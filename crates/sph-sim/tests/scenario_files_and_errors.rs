//! Scenario files: every file in `scenarios/` and `scenarios/formation/` loads and runs; bad files give errors that
//! name the file, the key and what was expected.
mod common;

use std::path::PathBuf;

use sph_sim::{RobotProfile, Scenario, SimError, TrialOptions, run_trial};

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

#[test]
fn every_scenario_file_loads_and_runs_a_few_seconds() {
    let mut count = 0;
    let entries = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .chain(std::fs::read_dir(scenarios_dir().join("formation")).unwrap());
    for entry in entries {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let mut s = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
        // The file is also a built-in with the same content.
        let stem = path.file_stem().unwrap().to_str().unwrap();
        assert_eq!(Scenario::builtin(stem).unwrap(), s, "{stem}: built-in differs from file");
        s.time_limit = 3.0;
        let mut c = common::Seeker::new(s.robots.count);
        let r = run_trial(
            &s,
            &mut c,
            &TrialOptions { profile: RobotProfile::IDEAL, seed: 3, record_trajectory: true },
        )
        .unwrap();
        assert!(r.valid, "{stem}: {:?}", r.invalid_reason);
        assert_eq!(r.trajectory.as_ref().unwrap().len(), 31, "{stem}: 3 s at 0.1 s = 30 cycles + the start");
        // The robots moved towards the goal.
        assert!(r.mean_path_length_m > 0.1, "{stem}: {}", r.mean_path_length_m);
        count += 1;
    }
    assert_eq!(count, sph_sim::scenario::BUILTIN_NAMES.len());
}

const GOOD: &str = r#"
name = "t"
[field]
width = 0.9
height = 0.9
[start]
min = [0.05, 0.35]
max = [0.25, 0.55]
[goal]
point = [0.75, 0.45]
[[obstacles]]
type = "circle"
centre = [0.45, 0.45]
radius = 0.1
"#;

fn err_of(text: &str) -> (String, String, String) {
    match Scenario::from_toml_str(text, "bad.toml") {
        Err(SimError::Scenario { file, key, message }) => (file, key, message),
        other => panic!("expected a scenario error, got {other:?}"),
    }
}

#[test]
fn good_file_is_accepted() {
    let s = Scenario::from_toml_str(GOOD, "good.toml").unwrap();
    assert_eq!(s.obstacles.len(), 1);
    assert_eq!(s.robots.count, 8);
    assert_eq!(s.time_limit, 100.0);
}

#[test]
fn typo_names_file_and_key() {
    let (file, key, msg) = err_of(&GOOD.replace("radius = 0.1", "radiuss = 0.1"));
    assert_eq!(file, "bad.toml");
    assert!(key.starts_with("obstacles[0]") || key.starts_with("obstacles.0"), "{key}");
    assert!(msg.contains("radiuss") && msg.contains("radius"), "{msg}");
    let (_, key, msg) = err_of(&GOOD.replace("[goal]", "[goal]\nspeed = 1.0"));
    assert!(key.contains("goal"), "{key}");
    assert!(msg.contains("speed"), "{msg}");
    let (_, _, msg) = err_of(&GOOD.replace("type = \"circle\"", "type = \"circel\""));
    assert!(msg.contains("circel"), "{msg}");
}

#[test]
fn negative_radius_is_rejected() {
    let (_, key, msg) = err_of(&GOOD.replace("radius = 0.1", "radius = -0.1"));
    assert_eq!(key, "obstacles[0].radius");
    assert!(msg.contains("> 0"), "{msg}");
}

#[test]
fn obstacle_over_start_or_goal_is_rejected() {
    let (_, key, msg) = err_of(&GOOD.replace("centre = [0.45, 0.45]", "centre = [0.2, 0.45]"));
    assert_eq!(key, "obstacles[0]");
    assert!(msg.contains("start area"), "{msg}");
    let (_, key, msg) = err_of(&GOOD.replace("centre = [0.45, 0.45]", "centre = [0.65, 0.45]"));
    assert_eq!(key, "obstacles[0]");
    assert!(msg.contains("goal"), "{msg}");
    // A box from the start area into the goal disc is caught (at the start area); turned
    // upright it is clear of both.
    let rotated = GOOD.replace(
        "type = \"circle\"\ncentre = [0.45, 0.45]\nradius = 0.1",
        "type = \"box\"\ncentre = [0.45, 0.45]\nsize = [0.5, 0.02]\nangle_deg = 0.0",
    );
    let (_, key, msg) = err_of(&rotated);
    assert_eq!(key, "obstacles[0]", "{msg}");
    assert!(
        Scenario::from_toml_str(&rotated.replace("angle_deg = 0.0", "angle_deg = 90.0"), "ok.toml").is_ok()
    );
}

#[test]
fn start_area_too_small_is_rejected() {
    let (_, key, msg) = err_of(&GOOD.replace("max = [0.25, 0.55]", "max = [0.15, 0.45]"));
    assert_eq!(key, "robots.count");
    assert!(msg.contains("too small"), "{msg}");
    let (_, key, _) = err_of(&GOOD.replace("max = [0.25, 0.55]", "max = [0.08, 0.38]"));
    assert_eq!(key, "start");
    // 8 robots fit in the paper's 0.2 m square, 30 do not.
    let (_, key, _) = err_of(&GOOD.replace("[goal]", "[robots]\ncount = 30\n[goal]"));
    assert_eq!(key, "robots.count");
}

#[test]
fn other_rules() {
    let (_, key, _) = err_of(&GOOD.replace("point = [0.75, 0.45]", "point = [1.75, 0.45]"));
    assert_eq!(key, "goal.point");
    let (_, key, _) = err_of(&GOOD.replace("width = 0.9", "width = 0.0"));
    assert_eq!(key, "field.width");
    let (_, key, msg) = err_of(&format!(
        "{GOOD}\n[[obstacles]]\ntype = \"polygon\"\npoints = [[0.4, 0.1], [0.5, 0.1], [0.42, 0.12], [0.45, 0.2]]\n"
    ));
    assert_eq!(key, "obstacles[1].points");
    assert!(msg.contains("convex"), "{msg}");
    let (_, key, msg) = err_of(&format!("{GOOD}\n[controllers.sph-obs]\nhh = 0.2\n"));
    assert_eq!(key, "controllers.sph-obs");
    assert!(msg.contains("hh"), "{msg}");
    let (_, key, _) = err_of(&format!("{GOOD}\n[controllers.sph-obz]\nh = 0.2\n"));
    assert_eq!(key, "controllers.sph-obz");
    let (_, key, msg) = err_of("name = \"x\"\nfield = {");
    assert_eq!(key, "<root>");
    assert!(msg.contains("line"), "{msg}");
    // Override that parses is applied.
    let s = Scenario::from_toml_str(&format!("{GOOD}\n[controllers.sph-obs]\nh = 0.2\n"), "ok.toml").unwrap();
    let spec =
        sph_sim::ControllerSpec::for_scenario(sph_core::registry::ControllerKind::SphObs, &s, "ok.toml")
            .unwrap();
    match spec.params {
        sph_core::registry::ControllerParams::Sph(p) => assert_eq!(p.h, 0.2),
        _ => panic!("wrong params"),
    }
}

#[test]
fn missing_file_and_unknown_name() {
    assert!(matches!(Scenario::load("no_such_field"), Err(SimError::UnknownScenario(_))));
    let e = Scenario::from_file(std::path::Path::new("/nonexistent/x.toml")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.toml"));
    assert!(Scenario::load("barricade").is_ok());
}

/// An override of `sph-obs-paper` must keep every option it does not name at the paper's
/// reading (an optional extension that is off must stay off, not be filled from the project
/// defaults).
#[test]
fn overrides_keep_unnamed_options_of_their_own_controller() {
    use sph_core::registry::{ControllerKind, ControllerParams};
    let table: toml::Table = toml::from_str("k_p = 2.5\n[detector]\nzeta = 0.25\n").expect("valid TOML");
    let got = sph_sim::controllers::resolve_params(ControllerKind::SphObsPaper, Some(&table)).expect("valid");
    let (ControllerParams::Sph(got), ControllerParams::Sph(mut want)) =
        (got, ControllerParams::defaults_for(ControllerKind::SphObsPaper))
    else {
        panic!("SPH parameters expected");
    };
    want.k_p = 2.5;
    want.detector.zeta = 0.25;
    assert_eq!(got, want);
    assert!(
        got.goal_horizon.is_none() && got.detector.stagnation.is_none() && got.detector.jam_guard.is_none()
    );
    // A typo is still caught, with its key.
    let bad: toml::Table = toml::from_str("[detector]\nzeta_typo = 0.25\n").expect("valid TOML");
    let e = sph_sim::controllers::resolve_params(ControllerKind::SphObs, Some(&bad)).unwrap_err();
    assert!(e.contains("zeta_typo"), "{e}");
}

#[test]
fn generated_table_is_optional_and_checked() {
    let gen_ = "[generated]\nfamily = \"walls\"\nseed = 7\ngenerator_version = 1\nneeds_retreat = true\n\
                shortest_path_m = 0.8\n[generated.params]\nwalls = 2\nslalom = true\n";
    let s = Scenario::from_toml_str(&format!("{GOOD}\n{gen_}"), "gen.toml").unwrap();
    let g = s.generated.as_ref().unwrap();
    assert_eq!((g.family.as_str(), g.seed, g.needs_retreat), ("walls", 7, true));
    assert_eq!(g.params.get("walls").and_then(|v| v.as_integer()), Some(2));
    assert!(Scenario::from_toml_str(GOOD, "good.toml").unwrap().generated.is_none());
    let (_, key, msg) = err_of(&format!("{GOOD}\n{}", gen_.replace("seed = 7", "seed = 7\nsed = 8")));
    assert!(key.contains("generated"), "{key}");
    assert!(msg.contains("sed"), "{msg}");
    let (_, key, _) = err_of(&format!("{GOOD}\n{}", gen_.replace("0.8", "-1.0")));
    assert_eq!(key, "generated.shortest_path_m");
}
