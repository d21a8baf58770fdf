//! The replay page from the command line: `run --replay` (with `--replay-trial`) and
//! `table --plots DIR` (one page per field and controller), and a bad `--replay-trial`.

mod common;

use common::{bin, fails, json, ok, tmp};

/// The JSON embedded in a replay page.
fn page_data(path: &std::path::Path) -> serde_json::Value {
    let html = std::fs::read_to_string(path).unwrap();
    let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

#[test]
fn run_writes_the_replay_of_the_chosen_trial() {
    let (j, h) = (tmp("replay-cli", "run.json"), tmp("replay-cli", "run.html"));
    ok(bin()
        .args(["run", "--scenario", "entry", "--controller", "bound", "--trials", "3", "--replay-trial", "2"])
        .arg("--json")
        .arg(&j)
        .arg("--replay")
        .arg(&h)
        .output()
        .unwrap());
    let d = page_data(&h);
    let rec = &json(&j)["rows"][0]["records"][2];
    assert_eq!(d["seed"], rec["seed"]);
    assert_eq!(d["seed"], 2);
    // The page's last frame is the record's last cycle (same trial re-run: same numbers).
    let last_cycle = d["cycles"].as_array().unwrap().last().unwrap().as_f64().unwrap();
    let t = last_cycle * d["period_s"].as_f64().unwrap();
    assert!((t - rec["sim_time_s"].as_f64().unwrap()).abs() < 1e-6, "{t} vs {}", rec["sim_time_s"]);
    assert_eq!(d["frames"][0].as_array().unwrap().len(), 8 * 3);
}

#[test]
fn replay_trial_outside_the_run_is_refused() {
    let h = tmp("replay-cli", "bad.html");
    let err = fails(
        bin()
            .args([
                "run",
                "--scenario",
                "entry",
                "--controller",
                "bound",
                "--trials",
                "2",
                "--replay-trial",
                "5",
            ])
            .arg("--replay")
            .arg(&h)
            .output()
            .unwrap(),
    );
    assert!(err.contains("--replay-trial 5") && err.contains("0..2"), "{err}");
    assert!(!h.exists());
}

#[test]
fn table_plots_writes_one_page_per_cell() {
    let dir = tmp("replay-cli", "plots");
    ok(bin()
        .args([
            "table",
            "--trials",
            "1",
            "--controllers",
            "bound,sph",
            "--scenarios",
            "entry,barricade",
            "--plots",
        ])
        .arg(&dir)
        .output()
        .unwrap());
    for field in ["entry", "barricade"] {
        for c in ["bound", "sph"] {
            let p = dir.join(format!("{field}_{c}.html"));
            let d = page_data(&p);
            assert_eq!(d["scenario"], field);
            assert_eq!(d["controller"], c);
            assert!(dir.join(format!("{field}_{c}.svg")).exists());
        }
    }
}
