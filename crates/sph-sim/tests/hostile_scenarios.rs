//! Scenario files a hostile but fair user writes: each is refused with an error naming the
//! file, the key and what was expected, before anything large is allocated.

use sph_sim::limits::{MAX_OBSTACLES, MAX_POINTS_PER_OBSTACLE, MAX_ROBOTS, MAX_TIME_LIMIT_S};
use sph_sim::{Obstacle, Scenario, SimError};

const BASE: &str = "name = \"h\"\nfield = { width = 0.9, height = 0.9 }\n\
    start = { min = [0.05, 0.35], max = [0.25, 0.55] }\ngoal = { point = [0.75, 0.45] }\n";

/// The key and message of a refused scenario text.
#[track_caller]
fn refused(text: &str) -> (String, String) {
    match Scenario::from_toml_str(text, "h.toml") {
        Err(SimError::Scenario { file, key, message }) => {
            assert_eq!(file, "h.toml");
            (key, message)
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn the_base_is_valid() {
    Scenario::from_toml_str(BASE, "h.toml").unwrap();
}

#[test]
fn extra_array_elements_are_refused() {
    for (from, to, key) in [
        ("min = [0.05, 0.35]", "min = [0.05, 0.35, 0.1]", "start.min"),
        ("point = [0.75, 0.45]", "point = [0.75, 0.45, 99.0, \"junk\"]", "goal.point"),
        ("point = [0.75, 0.45]", "point = [0.75]", "goal.point"),
    ] {
        let (k, m) = refused(&BASE.replace(from, to));
        assert_eq!(k, key, "{m}");
        assert!(m.contains("exactly 2 numbers"), "{m}");
    }
    let circle = "[[obstacles]]\ntype = \"circle\"\ncentre = [0.5, 0.2, 0.0]\nradius = 0.05\n";
    let (k, m) = refused(&format!("{BASE}{circle}"));
    assert!(k.starts_with("obstacles[0]") && m.contains("exactly 2"), "{k}: {m}");
    let poly = "[[obstacles]]\ntype = \"polygon\"\npoints = [[0.5, 0.1], [0.6, 0.1, 7.0], [0.55, 0.2]]\n";
    let (k, m) = refused(&format!("{BASE}{poly}"));
    assert!(k.starts_with("obstacles[0]") && m.contains("exactly 2"), "{k}: {m}");
}

#[test]
fn a_self_intersecting_polygon_is_not_convex() {
    // A pentagram: every vertex turns left, but the outline crosses itself.
    let pts: Vec<String> = (0..5)
        .map(|k| {
            let t = (2 * k) as f64 * std::f64::consts::TAU / 5.0;
            format!("[{:.4}, {:.4}]", 0.55 + 0.08 * t.cos(), 0.2 + 0.08 * t.sin())
        })
        .collect();
    let text = format!("{BASE}[[obstacles]]\ntype = \"polygon\"\npoints = [{}]\n", pts.join(", "));
    let (k, m) = refused(&text);
    assert_eq!(k, "obstacles[0].points");
    assert!(m.contains("simple convex polygon"), "{m}");
}

#[test]
fn spacing_below_the_robot_diameter_is_refused() {
    let (k, m) = refused(&format!("{BASE}[robots]\nmin_spacing = 0.01\n"));
    assert_eq!(k, "robots.min_spacing");
    assert!(m.contains("robot diameter 0.045"), "{m}");
    Scenario::from_toml_str(&format!("{BASE}[robots]\nmin_spacing = 0.045\n"), "h.toml").unwrap();
}

#[test]
fn sizes_above_the_limits_are_refused_before_allocation() {
    for count in [MAX_ROBOTS + 1, 1_000_000_000] {
        let (k, m) = refused(&format!("{BASE}[robots]\ncount = {count}\nmin_spacing = 0.045\n"));
        assert_eq!(k, "robots.count");
        assert!(m.contains("at most 1000000 robots") && m.contains("MAX_ROBOTS"), "{m}");
    }
    // 100,000 robots at a tiny spacing used to pass the check and abort in the density pass.
    let (k, _) = refused(&format!("{BASE}[robots]\ncount = 100000\nmin_spacing = 0.0001\n"));
    assert_eq!(k, "robots.min_spacing");

    let (k, m) = refused(&BASE.replace("name = \"h\"", "name = \"h\"\ntime_limit = 1e12"));
    assert_eq!(k, "time_limit");
    assert!(m.contains(&format!("at most {MAX_TIME_LIMIT_S}")), "{m}");

    let mut s = Scenario::from_toml_str(BASE, "h.toml").unwrap();
    s.obstacles = vec![Obstacle::Circle { centre: [0.5, 0.8], radius: 0.01 }; MAX_OBSTACLES + 1];
    let e = s.validate("many.toml").unwrap_err().to_string();
    assert!(e.contains("many.toml") && e.contains("`obstacles`") && e.contains("at most 100000"), "{e}");

    let mut s = Scenario::from_toml_str(BASE, "h.toml").unwrap();
    let points = vec![[0.5, 0.8]; MAX_POINTS_PER_OBSTACLE + 1];
    s.obstacles = vec![Obstacle::Chain { points, thickness: 0.01, closed: false }];
    let e = s.validate("chain.toml").unwrap_err().to_string();
    assert!(e.contains("obstacles[0].points") && e.contains("at most 10000 points"), "{e}");
}
