//! The simulator subcommands end to end, through the `sph-swarm` binary: `scenarios`
//! (listing, `--check` exit codes), `run` (JSON and plot), `table --resume` after a real
//! interruption, and `bench`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

mod common;

use common::{bin, json, ok, tmp};

#[test]
fn scenarios_lists_builtins_and_checks_files() {
    let out = ok(bin().arg("scenarios").output().unwrap());
    for name in ["entry", "dense_pillar", "barricade", "pocket_maze", "real_dense_pillar", "real_pocket_maze"]
    {
        assert!(out.contains(name), "{name} missing from:\n{out}");
    }
    let good = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/barricade.toml");
    let bad = tmp("sim-cli", "bad.toml");
    let text = std::fs::read_to_string(&good)
        .unwrap()
        .replace("size = [0.02, 0.50]", "size = [0.02, 0.50]\nangel_deg = 3.0");
    std::fs::write(&bad, text).unwrap();
    ok(bin().args(["scenarios", "--check"]).arg(&good).output().unwrap());
    let out = bin().args(["scenarios", "--check"]).arg(&good).arg(&bad).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("obstacles[0]") && err.contains("angel_deg"), "{err}");
}

#[test]
fn run_writes_one_row_and_a_plot() {
    let (j, p) = (tmp("sim-cli", "run.json"), tmp("sim-cli", "run.svg"));
    let out = ok(bin()
        .args(["run", "--scenario", "entry", "--controller", "bound", "--trials", "3", "--json"])
        .arg(&j)
        .arg("--plot")
        .arg(&p)
        .output()
        .unwrap());
    assert!(out.contains("bound"), "{out}");
    let doc = json(&j);
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["trials"], 3);
    assert_eq!(rows[0]["records"].as_array().unwrap().len(), 3);
    assert_eq!(rows[0]["scenario"], "entry");
    assert!(doc["version"].is_string() && doc["config"].is_object());
    let svg = std::fs::read_to_string(&p).unwrap();
    assert!(svg.starts_with("<svg") && svg.matches("<polyline").count() == 8, "one trajectory per robot");
    assert!(!Path::new(&format!("{}.partial.jsonl", j.display())).exists(), "checkpoint left behind");
}

#[test]
fn interrupted_table_resumes_to_the_same_results() {
    let args = [
        "table",
        "--trials",
        "16",
        "--controllers",
        "sph,rvo",
        "--scenarios",
        "pocket_maze",
        "--threads",
        "2",
    ];
    let a = tmp("sim-cli", "full.json");
    ok(bin().args(args).arg("--json").arg(&a).output().unwrap());

    let b = tmp("sim-cli", "cut.json");
    let cp = PathBuf::from(format!("{}.partial.jsonl", b.display()));
    let mut child = bin().args(args).arg("--json").arg(&b).spawn().unwrap();
    let t0 = Instant::now();
    // Interrupt once a few trials are checkpointed (or give up waiting and let it finish).
    while t0.elapsed() < Duration::from_secs(60) {
        let lines = std::fs::read_to_string(&cp).map(|t| t.lines().count()).unwrap_or(0);
        if lines >= 4 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    ok(bin().args(args).arg("--json").arg(&b).arg("--resume").output().unwrap());
    assert_eq!(json(&a)["rows"], json(&b)["rows"]);
    assert_eq!(json(&a)["config"], json(&b)["config"]);
}

#[test]
fn bench_writes_rows() {
    let j = tmp("sim-cli", "bench.json");
    ok(bin()
        .args(["bench", "--controller", "sph-obs,bound", "--robots", "10,40", "--json"])
        .arg(&j)
        .output()
        .unwrap());
    let rows = json(&j)["rows"].as_array().unwrap().clone();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert!(r["median_step_s"].as_f64().unwrap() > 0.0);
        assert_eq!(r["threads"], 1);
    }
}

#[test]
fn bench_density_by_neighbours_and_threads() {
    let j = tmp("sim-cli", "bench-neighbours.json");
    for (k, want) in [("20", 20.0), ("rest", 218.2)] {
        ok(bin()
            .args(["bench", "--robots", "3000", "--threads", "2", "--neighbours", k, "--json"])
            .arg(&j)
            .output()
            .unwrap());
        let doc = json(&j);
        let rows = doc["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0]["threads"], 2);
        let got = rows[0]["neighbours"].as_f64().unwrap();
        assert!((got - want).abs() < 0.1, "--neighbours {k}: {got}");
    }
    let out = bin().args(["bench", "--robots", "10", "--neighbours", "0"]).output().unwrap();
    assert!(!out.status.success());
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(msg.contains("--neighbours") && msg.contains("`0`"), "{msg}");
}
