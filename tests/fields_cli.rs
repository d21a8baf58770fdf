//! `sph-swarm fields generate` end to end, through the binary: the files it writes pass
//! `scenarios --check`, the same seed writes the same bytes, and bad input is a clear error.

use std::path::PathBuf;
use std::process::Output;

mod common;

use common::{bin, fails, ok, tmp};

fn generate(out: &PathBuf, family: &str, count: &str, seed: &str) -> Output {
    bin()
        .args(["fields", "generate", "--family", family, "--count", count, "--seed", seed, "--out"])
        .arg(out)
        .output()
        .unwrap()
}

fn files(dir: &PathBuf) -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    v.sort();
    v
}

#[test]
fn generated_fields_pass_the_check_and_repeat_byte_for_byte() {
    let a = tmp("fields-cli", "a");
    let out = ok(generate(&a, "all", "10", "10000"));
    assert_eq!(out.lines().count(), 10, "{out}");
    let written = files(&a);
    let names: Vec<_> =
        written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    for (i, fam) in ["walls", "pockets", "forest", "maze", "mixed"].iter().enumerate() {
        assert!(names.contains(&format!("{fam}-{:06}.toml", 10000 + i)), "{names:?}");
        assert!(names.contains(&format!("{fam}-{:06}.toml", 10005 + i)), "{names:?}");
    }
    let check = ok(bin().args(["scenarios", "--check"]).args(&written).output().unwrap());
    assert_eq!(check.lines().filter(|l| l.starts_with("ok: ")).count(), 10, "{check}");
    // Again into another directory: the same bytes. And a single seed alone: the same file.
    let b = tmp("fields-cli", "b");
    ok(generate(&b, "all", "10", "10000"));
    for (x, y) in written.iter().zip(files(&b)) {
        assert_eq!(std::fs::read(x).unwrap(), std::fs::read(&y).unwrap(), "{}", x.display());
    }
    let c = tmp("fields-cli", "c");
    ok(generate(&c, "maze", "1", "10003"));
    assert_eq!(
        std::fs::read(c.join("maze-010003.toml")).unwrap(),
        std::fs::read(a.join("maze-010003.toml")).unwrap()
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let d = tmp("fields-cli", "bad");
    let err = fails(generate(&d, "walz", "3", "0"));
    assert!(err.contains("--family") && err.contains("walz") && err.contains("walls"), "{err}");
    let err = fails(generate(&d, "walls", "0", "0"));
    assert!(err.contains("--count") && err.contains("at least 1"), "{err}");
    let file = tmp("fields-cli", "a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let err = fails(generate(&file, "walls", "2", "0"));
    assert!(err.contains("a-file") && err.contains("is a file"), "{err}");
    let err = fails(generate(&d, "walls", "2", "18446744073709551615"));
    assert!(err.contains("seed"), "{err}");
}
