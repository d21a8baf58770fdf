//! Checkpoints and results files: what a resume finds (empty, header only, torn last line),
//! the file is replaced and never truncated, stale temporaries go, and batches too large or
//! with a seed range past 2^64 are refused before they start.

use std::path::PathBuf;

use sph_core::registry::ControllerKind;
use sph_sim::{
    BatchJob, BatchOptions, Checkpoint, ControllerSpec, RobotProfile, Scenario, SimError, inspect_checkpoint,
    run_batch, write_atomic,
};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sph-cp-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn spec() -> (Scenario, ControllerSpec) {
    let mut s = Scenario::builtin("entry").unwrap();
    s.time_limit = 1.0;
    let c = ControllerSpec::for_scenario(ControllerKind::Bound, &s, "entry").unwrap();
    (s, c)
}

fn opts(trials: usize, base_seed: u64) -> BatchOptions {
    BatchOptions { trials, base_seed, profile: RobotProfile::IDEAL, record_trajectory: false }
}

#[test]
fn resume_reports_what_the_checkpoint_holds() {
    let d = dir("resume");
    let (s, c) = spec();
    let jobs = [BatchJob { scenario_name: "entry".into(), scenario: s, controller: &c }];
    let config = serde_json::json!({"t": "resume"});
    let path = d.join("r.json.partial.jsonl");
    let cp = Checkpoint { path: path.clone(), resume: false };
    run_batch(&jobs, &opts(3, 0), &config, Some(&cp), &|| {}).unwrap();
    let full = std::fs::read_to_string(&path).unwrap();
    assert_eq!(full.lines().count(), 4, "{full}");
    let found = inspect_checkpoint(&path, &config).unwrap();
    assert_eq!((found.exists, found.has_header, found.trials_kept, found.lines_dropped), (true, true, 3, 0));

    // A torn last line: counted as dropped, the others kept.
    let torn = format!("{}{}", full, &full.lines().nth(1).unwrap()[..20]);
    std::fs::write(&path, &torn).unwrap();
    let found = inspect_checkpoint(&path, &config).unwrap();
    assert_eq!((found.trials_kept, found.lines_dropped), (3, 1));

    // Header only, and empty: nothing kept, and said so (has_header tells them apart).
    std::fs::write(&path, format!("{}\n", full.lines().next().unwrap())).unwrap();
    assert_eq!(inspect_checkpoint(&path, &config).unwrap().trials_kept, 0);
    std::fs::write(&path, "").unwrap();
    let found = inspect_checkpoint(&path, &config).unwrap();
    assert!(found.exists && !found.has_header);
    // Absent.
    assert!(!inspect_checkpoint(&d.join("none"), &config).unwrap().exists);
}

#[test]
fn a_resume_replaces_the_checkpoint_instead_of_truncating_it() {
    let d = dir("replace");
    let (s, c) = spec();
    let jobs = [BatchJob { scenario_name: "entry".into(), scenario: s, controller: &c }];
    let config = serde_json::json!({"t": "replace"});
    let path = d.join("r.json.partial.jsonl");
    run_batch(&jobs, &opts(2, 0), &config, Some(&Checkpoint { path: path.clone(), resume: false }), &|| {})
        .unwrap();
    // A hard link stands for "the old file": write-then-rename leaves it whole, while
    // truncating in place would empty it too.
    let old = d.join("old");
    let _ = std::fs::remove_file(&old);
    std::fs::hard_link(&path, &old).unwrap();
    let before = std::fs::read_to_string(&old).unwrap();
    run_batch(&jobs, &opts(2, 0), &config, Some(&Checkpoint { path: path.clone(), resume: true }), &|| {})
        .unwrap();
    assert_eq!(std::fs::read_to_string(&old).unwrap(), before);
    assert_eq!(std::fs::read_to_string(&path).unwrap().lines().count(), 3);
}

#[test]
fn write_atomic_removes_stale_temporaries_and_refuses_directories() {
    let d = dir("atomic");
    let out = d.join("out.json");
    // A temporary of a process that no longer runs (no PID is that large on Linux).
    let stale = d.join(".out.json.tmp.4294967295");
    std::fs::write(&stale, "half").unwrap();
    write_atomic(&out, b"{}").unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "{}");
    if std::path::Path::new("/proc/self").exists() {
        assert!(!stale.exists(), "stale temporary left behind");
    }
    let e = write_atomic(&d, b"{}").unwrap_err().to_string();
    assert!(e.contains("is a directory"), "{e}");
}

#[test]
fn batches_past_the_limits_are_refused_before_they_start() {
    let (s, c) = spec();
    let jobs = [BatchJob { scenario_name: "entry".into(), scenario: s, controller: &c }];
    let config = serde_json::json!({});
    match run_batch(&jobs, &opts(1_000_000_000, 0), &config, None, &|| {}) {
        Err(SimError::Limit(m)) => assert!(m.contains("1000000000 trials") && m.contains("1000000"), "{m}"),
        other => panic!("expected a limit error, got {other:?}"),
    }
    match run_batch(&jobs, &opts(2, u64::MAX), &config, None, &|| {}) {
        Err(SimError::Limit(m)) => assert!(m.contains("overflows"), "{m}"),
        other => panic!("expected a limit error, got {other:?}"),
    }
}
