//! Helpers shared by the command-line tests: the binary, a scratch directory per test file,
//! and the two ways a run may end.

#![allow(dead_code)] // each test file uses the helpers it needs

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `sph-swarm` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sph-swarm"))
}

/// `name` in a scratch directory of its own for this test file (`prefix`) and process.
pub fn tmp(prefix: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-{prefix}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The standard output of a run that must succeed.
pub fn ok(out: Output) -> String {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The error text of a run that must fail cleanly: exit status 1 (not a panic's 101) and no
/// panic message.
pub fn fails(out: Output) -> String {
    assert_eq!(out.status.code(), Some(1), "expected a clean failure: {out:?}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// A JSON file, parsed.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
