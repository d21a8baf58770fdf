//! The large-swarm commands end to end: `bench --sim` (the real-time factor), `goal-plot`
//! (fraction in the goal against time) and the large fields in `scenarios`.

mod common;

use common::{bin, fails, json, ok, tmp};

#[test]
fn scenarios_lists_the_large_fields() {
    let out = ok(bin().arg("scenarios").output().unwrap());
    for name in ["dense_pillar_1000", "pocket_maze_1000", "plaza_1000", "plaza_10000"] {
        assert!(out.contains(name), "{name} missing from:\n{out}");
    }
}

#[test]
fn bench_sim_reports_the_real_time_factor() {
    let j = tmp("large-cli", "rt.json");
    let out = ok(bin()
        .args(["bench", "--sim", "plaza_1000", "--controller", "bound", "--sim-time", "0.5", "--json"])
        .arg(&j)
        .output()
        .unwrap());
    assert!(out.contains("plaza_1000") && out.contains("× real"), "{out}");
    let doc = json(&j);
    let r = &doc["rows"][0]["report"];
    assert_eq!(r["robots"], 1000);
    assert_eq!(r["sim_time_s"], 0.5);
    assert_eq!(r["outcome"], "running");
    assert!(r["realtime_factor"].as_f64().unwrap() > 0.0 && r["wall_s"].as_f64().unwrap() > 0.0, "{r}");
    let err = fails(bin().args(["bench", "--sim", "plaza_1000", "--sim-time", "0"]).output().unwrap());
    assert!(err.contains("--sim-time 0") && err.contains("positive"), "{err}");
    let err = fails(bin().args(["bench", "--sim", "no_such_field"]).output().unwrap());
    assert!(err.contains("no_such_field"), "{err}");
}

#[test]
fn goal_plot_draws_runs_of_large_swarms_and_refuses_small_ones() {
    let field = tmp("large-cli", "open120.toml");
    std::fs::write(
        &field,
        "name = \"open120\"\ndescription = \"open field\"\ntime_limit = 2.0\n[field]\nwidth = 4.0\nheight = 4.0\n\
         [start]\nmin = [0.2, 0.2]\nmax = [1.6, 3.8]\n[goal]\npoint = [3.0, 2.0]\nradius = 0.8\nspeed_threshold = 0.1\n\
         [robots]\ncount = 120\n",
    )
    .unwrap();
    let (j, svg) = (tmp("large-cli", "open120.json"), tmp("large-cli", "goal.svg"));
    ok(bin()
        .args(["run", "--controller", "bound", "--trials", "2", "--scenario"])
        .arg(&field)
        .arg("--json")
        .arg(&j)
        .output()
        .unwrap());
    let out = ok(bin().arg("goal-plot").arg(&j).arg("--out").arg(&svg).output().unwrap());
    assert!(out.contains("open120 / bound (2 trials"), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(text.matches("<polyline").count(), 1, "{text}");
    // An 8-robot run records no goal fraction: a clear error, no plot.
    let small = tmp("large-cli", "entry.json");
    ok(bin()
        .args(["run", "--scenario", "entry", "--controller", "bound", "--trials", "1", "--json"])
        .arg(&small)
        .output()
        .unwrap());
    let err = fails(
        bin().arg("goal-plot").arg(&small).arg("--out").arg(tmp("large-cli", "none.svg")).output().unwrap(),
    );
    assert!(err.contains("at least 100 robots"), "{err}");
}
