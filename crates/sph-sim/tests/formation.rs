//! Formation scenarios: the `[formation]` schema and its errors, unreachable targets, the
//! trial's per-robot targets and metrics, the results rows, and the neighbour guard of the
//! detector (no phantom points in free space), and convergence in free space.

use sph_core::registry::ControllerKind;
use sph_sim::formation::{FormationRun, FormationTargets};
use sph_sim::{ControllerFactory, ControllerSpec, RobotProfile, Scenario, TableRow, TrialOptions, run_trial};

/// A free 0.9 m field: `count` robots start on the left and fill a square on the right.
fn free_field(count: usize, assignment: &str) -> String {
    format!(
        r#"
name = "free_square"
time_limit = 60.0
field = {{ width = 0.9, height = 0.9 }}
start = {{ min = [0.03, 0.15], max = [0.28, 0.75] }}
goal = {{ point = [0.7, 0.45] }}
robots = {{ count = {count} }}
[formation]
assignment = "{assignment}"
shape = {{ type = "polygon", points = [[0.58, 0.3], [0.84, 0.3], [0.84, 0.6], [0.58, 0.6]] }}
"#
    )
}

fn run(s: &Scenario, kind: ControllerKind, seed: u64) -> sph_sim::TrialRecord {
    let spec = ControllerSpec::for_scenario(kind, s, &s.name).unwrap();
    let mut c = spec.build(s.robots.count, seed).unwrap();
    let opts = TrialOptions { profile: RobotProfile::IDEAL, seed, record_trajectory: false };
    run_trial(s, c.as_mut(), &opts).unwrap()
}

#[test]
fn formation_errors_name_the_file_and_the_key() {
    let good = free_field(20, "hungarian");
    assert!(Scenario::from_toml_str(&good, "ok.toml").is_ok());
    let cases = [
        (good.replace("assignment =", "asignment ="), "formation"),
        (good.replace(r#""hungarian""#, r#""greedy""#), "formation.assignment"),
        (good.replace("[formation]", "[formation]\ntolerance = -0.01"), "formation.tolerance"),
        (good.replace("[formation]", "[formation]\nsuccess_fraction = 1.5"), "formation.success_fraction"),
        (good.replace("[formation]", "[formation]\nblocked_targets = \"drop\""), "formation.blocked_targets"),
        (good.replace(r#"type = "polygon""#, r#"type = "text""#), "formation.shape"),
        (good.replace(r#"type = "polygon""#, r#"type = "points""#), "formation.shape.points"),
        (good.replace("[0.84, 0.6]", "[0.84, 1.6]"), "formation.shape.points"),
        // 20 robots in a 4 cm square: targets closer than a robot diameter.
        (good.replace("0.84", "0.62").replace("0.6]", "0.34]"), "formation.shape"),
    ];
    for (text, key) in cases {
        let e = Scenario::from_toml_str(&text, "bad.toml").unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains(key), "{key}: {e}");
    }
}

#[test]
fn targets_inside_an_obstacle_are_unreachable_and_reported() {
    let s = Scenario::builtin("formation_square_blocked").unwrap();
    let t = FormationTargets::new(&s, s.formation.as_ref().unwrap(), "blocked").unwrap();
    assert_eq!(t.targets.len(), 24);
    let unreachable = t.unreachable();
    assert!(unreachable > 0 && unreachable < 24, "{unreachable}");
    // At the default tolerance (the robot radius) a target is unreachable exactly when it
    // lies inside the box (x from 0.75 to 0.85).
    for (p, r) in t.targets.iter().zip(&t.reachable) {
        assert_eq!(!r, p[0] > 0.75, "{p:?}");
    }
    let mut short = s.clone();
    short.time_limit = 0.5;
    let rec = run(&short, ControllerKind::SphObs, 0);
    assert_eq!(rec.formation.as_ref().unwrap().unreachable_targets, unreachable);
}

#[test]
fn every_builtin_formation_field_loads_with_its_targets() {
    for name in sph_sim::scenario::FORMATION_FIELDS.iter().chain(&["formation_toio_8"]) {
        let s = Scenario::builtin(name).unwrap();
        let n = s.robots.count;
        let run = FormationRun::new(&s).unwrap();
        assert_eq!(run.targets().targets.len(), n, "{name}");
        if *name != "formation_toio_8" {
            assert!((20..=100).contains(&n), "{name}: {n}");
        }
    }
}

#[test]
fn hungarian_assignment_is_the_optimal_one_and_fixed_keeps_index_order() {
    let s = Scenario::from_toml_str(&free_field(6, "hungarian"), "h.toml").unwrap();
    let mut f = FormationRun::new(&s).unwrap();
    let pts: Vec<_> = f.targets().targets.iter().map(|t| sph_core::math::Vector::new(t[0], t[1])).collect();
    // Robots sitting on the targets in reverse order get exactly those targets.
    let obs: Vec<_> =
        pts.iter().rev().map(|p| sph_core::controller::RobotObservation::new(*p, 0.0)).collect();
    assert!(f.update_assignment(0, &obs, &[]).unwrap());
    assert_eq!(f.assignment(), &[5, 4, 3, 2, 1, 0]);
    assert!(!f.update_assignment(10, &obs, &[]).unwrap(), "hungarian solves once");
    let s = Scenario::from_toml_str(&free_field(6, "fixed"), "f.toml").unwrap();
    let mut f = FormationRun::new(&s).unwrap();
    assert!(!f.update_assignment(0, &obs, &[]).unwrap());
    assert_eq!(f.assignment(), &[0, 1, 2, 3, 4, 5]);
    let s = Scenario::from_toml_str(&free_field(6, "dynamic"), "d.toml").unwrap();
    let mut f = FormationRun::new(&s).unwrap();
    assert!(
        f.update_assignment(0, &obs, &[]).unwrap()
            && !f.update_assignment(5, &obs, &[]).unwrap()
            && f.update_assignment(10, &obs, &[]).unwrap()
    );
    assert_eq!(f.assignment(), &[5, 4, 3, 2, 1, 0]);
    // Hysteresis: robots 0 and 1 swap places. Swapping their targets too shortens the mean
    // squared distance by (2 d²)/6 per robot, d their distance: kept below the margin, taken
    // above it.
    let swapped = |obs: &[sph_core::controller::RobotObservation]| {
        let mut o = obs.to_vec();
        o.swap(0, 1);
        o
    };
    let d2 = (pts[5] - pts[4]).norm_squared() as f64;
    let gain = 2.0 * 2.0 * d2 / 6.0;
    assert!(gain > sph_sim::formation::REASSIGN_MARGIN, "the free field's spacing gives {gain}");
    assert!(f.update_assignment(20, &swapped(&obs), &[]).unwrap());
    assert_eq!(f.assignment(), &[4, 5, 3, 2, 1, 0], "a gain of {gain} m² per robot is taken");
    // Robots 0 and 1 both near the midpoint of their two targets, each 1 mm past it towards
    // the other's: the swap is better, by 4·D·1 mm / 6 per robot (D the targets' distance),
    // below the margin, so the current matching is kept.
    let (ta, tb) = (f.assigned()[0], f.assigned()[1]);
    let (m, u) = ((ta + tb) * 0.5, (tb - ta).normalize());
    let mut near = swapped(&obs);
    near[0] = sph_core::controller::RobotObservation::new(m + u * 0.001, 0.0);
    near[1] = sph_core::controller::RobotObservation::new(m - u * 0.001, 0.0);
    let gain = 4.0 * (tb - ta).norm() as f64 * 0.001 / 6.0;
    assert!(gain > 0.0 && gain < sph_sim::formation::REASSIGN_MARGIN);
    let before = f.assignment().to_vec();
    assert!(f.update_assignment(40, &near, &[]).unwrap());
    assert_eq!(f.assignment(), &before[..], "a gain of {gain} m² per robot is not taken");
}

/// The neighbour guard: robots with their own targets, crossing each other's paths in free
/// space (index-order assignment), are held and pushed by their neighbours, and record no
/// collision point (without the guard 7 of these 20 seeds record some; docs/extensions.md §6);
/// the shape still forms to within a few centimetres.
/// With settling on the targets (the default `settle`), a free-space formation converges:
/// 20 robots fill the square in at least 9 of 10 trials, with the mean occupancy at the
/// success fraction.
#[test]
fn free_space_formation_converges() {
    let s = Scenario::from_toml_str(&free_field(20, "hungarian"), "free.toml").unwrap();
    let recs: Vec<_> = (0..10).map(|seed| run(&s, ControllerKind::SphObs, seed)).collect();
    let ok = recs.iter().filter(|r| r.success).count();
    let occupancy = recs.iter().map(|r| r.formation.as_ref().unwrap().occupancy).sum::<f64>() / 10.0;
    assert!(ok >= 9, "{ok}/10 succeeded");
    assert!(occupancy >= 0.95, "mean occupancy {occupancy}");
}

/// The blocked-target rule on the box square (five targets inside the box) and behind the
/// pocket (every target reachable): it moves box targets only, and none behind the pocket.
#[test]
fn blocked_targets_are_the_unreachable_ones() {
    let boxed = Scenario::builtin("formation_square_blocked").unwrap();
    let truth = FormationTargets::new(&boxed, boxed.formation.as_ref().unwrap(), "box").unwrap();
    let mut moved = 0;
    for seed in 0..6 {
        let f = run(&boxed, ControllerKind::SphObs, seed).formation.unwrap();
        for m in &f.relocated_targets {
            assert!(!truth.reachable[m.target], "seed {seed}: moved reachable target {m:?}");
            // Outside the box by 0.01 m: a robot pressed on the box stands within 0.0125 m of
            // it, inside the tolerance (0.0225 m).
            assert!(
                m.to[0] < 0.75 - 0.01 || m.to[1] > 0.62 + 0.01 || m.to[1] < 0.26 - 0.01,
                "{m:?} is in the box"
            );
        }
        moved += f.relocated_targets.len();
    }
    // Seeds 0–5 move 20: five in each of four trials; the other two succeed with none moved.
    assert!(moved >= 15, "{moved} box targets moved over six trials");
    let pocket = Scenario::builtin("formation_square_pocket").unwrap();
    for seed in 0..2 {
        let f = run(&pocket, ControllerKind::SphObs, seed).formation.unwrap();
        assert!(f.relocated_targets.is_empty(), "seed {seed}: {:?}", f.relocated_targets);
    }
    // `keep` switches the rule off.
    let mut kept = boxed.clone();
    if let Some(f) = kept.formation.as_mut() {
        f.blocked_targets = sph_sim::scenario::BlockedTargets::Keep;
    }
    assert!(run(&kept, ControllerKind::SphObs, 0).formation.unwrap().relocated_targets.is_empty());
}

#[test]
fn free_space_formation_records_no_phantom_points() {
    let s = Scenario::from_toml_str(&free_field(20, "fixed"), "free.toml").unwrap();
    for seed in 0..20 {
        let rec = run(&s, ControllerKind::SphObs, seed);
        assert_eq!(rec.collision_points_detected, 0, "seed {seed}: {:?}", rec.collision_points);
        let f = rec.formation.unwrap();
        assert!(f.unreachable_targets == 0 && f.matched_error_mean_m < 0.03, "seed {seed}: {f:?}");
        assert!(f.occupancy >= 0.5, "seed {seed}: {f:?}");
    }
}

#[test]
fn formation_rows_add_the_formation_columns_and_navigation_rows_do_not() {
    let mut s = Scenario::from_toml_str(&free_field(20, "hungarian"), "free.toml").unwrap();
    s.time_limit = 2.0;
    let rec = run(&s, ControllerKind::RvoAssign, 1);
    let row = TableRow::summarise("free", "rvo-assign", "ideal", vec![rec.clone()]);
    let v = serde_json::to_value(&row).unwrap();
    for k in [
        "mean_occupancy",
        "mean_t90_s",
        "mean_matched_error_m",
        "mean_hausdorff_m",
        "successes",
        "mean_time_s",
    ] {
        assert!(v.get(k).is_some(), "{k} in {v}");
    }
    let back: TableRow = serde_json::from_value(v).unwrap();
    assert_eq!(back, row);
    let f = rec.formation.as_ref().unwrap();
    // Every robot is matched (as many reachable targets as robots): none is farther from its
    // nearest target than from its matched one.
    assert!(f.matched_error_mean_m > 0.0 && f.hausdorff_m <= f.matched_error_max_m + 1e-9);

    let mut nav = Scenario::builtin("barricade").unwrap();
    nav.time_limit = 1.0;
    let rec = run(&nav, ControllerKind::Rvo, 1);
    assert!(rec.formation.is_none());
    let v = serde_json::to_value(TableRow::summarise("barricade", "rvo", "ideal", vec![rec])).unwrap();
    for k in ["mean_occupancy", "mean_t90_s", "mean_matched_error_m", "mean_hausdorff_m", "formation"] {
        assert!(v.get(k).is_none(), "{k}");
    }
    assert!(v["records"][0].get("formation").is_none());
    assert!(serde_json::to_value(&nav).unwrap().get("formation").is_none());
}
