//! `sph-swarm suite` end to end, through the binary: counts add up, intervals contain their
//! estimates, the same numbers at one and two threads, an interrupted suite resumed to the
//! same results, a resume over changed field files refused, and clear errors for bad input.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::Value;

mod common;

use common::{bin, fails, json, ok, tmp};

/// Three built-in fields under family-prefixed names: two `disc`, one `pillars`.
fn fields_dir() -> PathBuf {
    let dir = tmp("suite-cli", "fields");
    std::fs::create_dir_all(&dir).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for (from, to) in
        [("entry", "disc-entry"), ("entry_doorway", "disc-doorway"), ("dense_pillar", "pillars-dense")]
    {
        std::fs::copy(src.join(format!("{from}.toml")), dir.join(format!("{to}.toml"))).unwrap();
    }
    std::fs::write(dir.join("README.txt"), "not a field").unwrap();
    dir
}

fn suite(fields: &Path, json: &Path, threads: &str) -> Command {
    let mut c = bin();
    c.arg("suite")
        .arg("--fields")
        .arg(fields)
        .args(["--trials", "2", "--threads", threads, "--json"])
        .arg(json);
    c
}

fn failures_total(g: &Value) -> u64 {
    g["failures"].as_object().unwrap().values().map(|f| f["count"].as_u64().unwrap()).sum()
}

fn check_counts(doc: &Value) {
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let names: Vec<&str> = rows.iter().map(|r| r["scenario"].as_str().unwrap()).collect();
    assert_eq!(names, ["disc-doorway", "disc-entry", "pillars-dense"], "file-name order");
    let s = &doc["summary"];
    for g in rows.iter().chain(s["by_family"].as_array().unwrap()).chain(s["by_count"].as_array().unwrap()) {
        let (n, k) = (g["trials"].as_u64().unwrap(), g["successes"].as_u64().unwrap());
        assert_eq!(k + failures_total(g), n, "successes + failures = trials: {g}");
        let p = g["success_rate"].as_f64().unwrap();
        let (lo, hi) = (g["ci_low"].as_f64().unwrap(), g["ci_high"].as_f64().unwrap());
        assert!(0.0 <= lo && lo <= p && p <= hi && hi <= 1.0, "{g}");
    }
    for r in rows {
        assert_eq!(r["records"].as_array().unwrap().len(), 2);
    }
    let fam: Vec<(&str, u64)> = s["by_family"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| (g["family"].as_str().unwrap(), g["trials"].as_u64().unwrap()))
        .collect();
    assert_eq!(fam, [("disc", 4), ("pillars", 2)]);
    let by_count = s["by_count"].as_array().unwrap();
    assert_eq!(
        (by_count.len(), &by_count[0]["robots"], &by_count[0]["trials"]),
        (1, &Value::from(8), &Value::from(6))
    );
    let all = &s["overall"][0];
    assert_eq!(
        (all["controller"].as_str(), all["trials"].as_u64(), all["fields"].as_u64()),
        (Some("sph-obs"), Some(6), Some(3))
    );
    let successes: u64 = rows.iter().map(|r| r["successes"].as_u64().unwrap()).sum();
    assert_eq!(all["successes"].as_u64(), Some(successes));
    let files = doc["config"]["files"].as_array().unwrap();
    assert_eq!(files.len(), 3);
    assert!(files.iter().all(|f| f["hash"].as_str().unwrap().starts_with("fnv1a64:")));
    assert_eq!(doc["config"]["controllers"], serde_json::json!(["sph-obs"]));
}

#[test]
fn suite_counts_threads_resume_and_errors() {
    let dir = fields_dir();
    let (a, csv, plot) = (tmp("suite-cli", "a.json"), tmp("suite-cli", "a.csv"), tmp("suite-cli", "a.svg"));
    let out = ok(suite(&dir, &a, "2").arg("--csv").arg(&csv).arg("--plot").arg(&plot).output().unwrap());
    assert!(out.contains("disc") && out.contains("pillars") && out.contains("overall"), "{out}");
    let doc = json(&a);
    check_counts(&doc);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 3, "header + one line per family");
    assert!(std::fs::read_to_string(&plot).unwrap().starts_with("<svg"));
    assert!(!Path::new(&format!("{}.partial.jsonl", a.display())).exists(), "checkpoint left behind");

    // One thread: the same document.
    let b = tmp("suite-cli", "b.json");
    ok(suite(&dir, &b, "1").output().unwrap());
    assert_eq!(json(&b), doc);

    // Interrupted once a trial is checkpointed, its results file deleted, then resumed.
    let c = tmp("suite-cli", "c.json");
    let cp = PathBuf::from(format!("{}.partial.jsonl", c.display()));
    let mut child = suite(&dir, &c, "1").spawn().unwrap();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(120) {
        let lines = std::fs::read_to_string(&cp).map(|t| t.lines().count()).unwrap_or(0);
        if lines >= 3 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_file(&c);
    ok(suite(&dir, &c, "2").arg("--resume").output().unwrap());
    assert_eq!(json(&c), doc);

    // A partial checkpoint made from the finished run's records (jobs are fields in file
    // order; half the trials and a torn last line): resumed, the same document.
    let e = tmp("suite-cli", "e.json");
    let mut text = format!("{}\n", serde_json::json!({"checkpoint": 1, "config": doc["config"]}));
    for (j, row) in doc["rows"].as_array().unwrap().iter().enumerate() {
        let record = &row["records"][j % 2];
        text += &format!("{}\n", serde_json::json!({"job": j, "trial": j % 2, "record": record}));
    }
    text += r#"{"job": 2, "trial": 1, "rec"#;
    std::fs::write(format!("{}.partial.jsonl", e.display()), text).unwrap();
    ok(suite(&dir, &e, "2").arg("--resume").output().unwrap());
    assert_eq!(json(&e), doc);

    // A checkpoint of these fields, then a field edited: the resume is refused, naming it.
    let d = tmp("suite-cli", "d.json");
    let header = serde_json::json!({"checkpoint": 1, "config": doc["config"]});
    std::fs::write(format!("{}.partial.jsonl", d.display()), format!("{header}\n")).unwrap();
    let entry = dir.join("disc-entry.toml");
    let text = std::fs::read_to_string(&entry).unwrap();
    std::fs::write(&entry, format!("{text}\n# edited\n")).unwrap();
    let err = fails(suite(&dir, &d, "2").arg("--resume").output().unwrap());
    assert!(err.contains("disc-entry.toml: changed") && err.contains("checkpoint"), "{err}");
    std::fs::write(&entry, text).unwrap();
}

#[test]
fn bad_input_is_a_clear_error() {
    let empty = tmp("suite-cli", "empty");
    std::fs::create_dir_all(&empty).unwrap();
    let j = tmp("suite-cli", "bad.json");
    let err = fails(suite(&empty, &j, "1").output().unwrap());
    assert!(err.contains("no .toml") && err.contains("empty"), "{err}");

    let err = fails(suite(&tmp("suite-cli", "does-not-exist"), &j, "1").output().unwrap());
    assert!(err.contains("does-not-exist"), "{err}");

    let bad = tmp("suite-cli", "badfields");
    std::fs::create_dir_all(&bad).unwrap();
    let good =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/entry.toml")).unwrap();
    std::fs::write(bad.join("a-ok.toml"), &good).unwrap();
    std::fs::write(bad.join("b-typo.toml"), good.replace("count = 8", "cuont = 8")).unwrap();
    std::fs::write(bad.join("c-radius.toml"), good.replace("radius = 0.12", "radius = -1.0")).unwrap();
    let err = fails(suite(&bad, &j, "1").output().unwrap());
    assert!(err.contains("2 of 3"), "{err}");
    assert!(err.contains("b-typo.toml") && err.contains("cuont"), "{err}");
    assert!(err.contains("c-radius.toml") && err.contains("obstacles[0].radius"), "{err}");
    assert!(!j.exists());

    let err = fails(suite(&bad, &j, "1").args(["--controller", "sph-obs,nope"]).output().unwrap());
    assert!(err.contains("nope"), "{err}");
}
