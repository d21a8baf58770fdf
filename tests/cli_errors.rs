//! Bad command lines and interruptions, through the `sph-swarm` binary: each bad value is
//! refused before the run starts with a message naming the flag, and a checkpoint survives
//! Ctrl-C and `kill -9` at any instant of a resume.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::{bin, fails, tmp};

/// A short field (1 s trials) so the runs below are quick.
fn short_scenario() -> PathBuf {
    let p = tmp("cli-errors", "short.toml");
    std::fs::write(
        &p,
        "name = \"short\"\ntime_limit = 1.0\nfield = { width = 0.9, height = 0.9 }\n\
         start = { min = [0.05, 0.35], max = [0.25, 0.55] }\ngoal = { point = [0.75, 0.45] }\n",
    )
    .unwrap();
    p
}

/// The error of `args`, which must fail cleanly and fast (before any trial runs).
#[track_caller]
fn refused(args: &[&str]) -> String {
    let t0 = Instant::now();
    let err = fails(bin().args(args).output().unwrap());
    assert!(t0.elapsed() < Duration::from_secs(20), "{args:?} took {:?}", t0.elapsed());
    err
}

#[test]
fn bad_values_are_refused_first_naming_the_flag() {
    let run = ["run", "--scenario", "entry", "--controller", "sph-obs"];
    fn with<'a>(run: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [run, extra].concat()
    }
    let e = refused(&with(&run, &["--trials", "0"]));
    assert!(e.contains("--trials") && e.contains("at least 1"), "{e}");
    let e = refused(&with(&run, &["--trials", "2", "--seed", "18446744073709551615"]));
    assert!(e.contains("--seed") && e.contains("overflows"), "{e}");
    let e = refused(&with(&run, &["--trials", "1000000000"]));
    assert!(e.contains("--trials") && e.contains("limit"), "{e}");
    // Negative numbers are read as values, and refused under their own names.
    let e = refused(&with(&run, &["--friction", "-1"]));
    assert!(e.contains("--friction") && e.contains("-1"), "{e}");
    let e = refused(&with(&run, &["--nominal-latency", "-0.1"]));
    assert!(e.contains("--nominal-latency") && !e.contains("--latency:"), "{e}");
    let e = refused(&with(&run, &["--latency=-0.1"]));
    assert!(e.contains("--latency"), "{e}");
    let e = refused(&with(&run, &["--jitter", "-0.05"]));
    assert!(e.contains("--jitter") && e.contains("-0.05"), "{e}");
    let e = refused(&with(&run, &["--loss", "1"]));
    assert!(e.contains("--loss") && e.contains("[0, 1)"), "{e}");
    // Output paths, checked before the 50 trials rather than after.
    let dir = tmp("cli-errors", "outdir");
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let e = refused(&with(&run, &["--json", d]));
    assert!(e.contains("--json") && e.contains("is a directory"), "{e}");
    assert!(!Path::new(&format!("{d}.partial.jsonl")).exists());
    let e = refused(&with(&run, &["--plot", "fig.pdf"]));
    assert!(e.contains("--plot") && e.contains(".svg or .png"), "{e}");
    let e = refused(&with(&run, &["--json", "/nonexistent-dir/x.json"]));
    assert!(e.contains("does not exist"), "{e}");
    let e = refused(&["bench", "--robots", "10000000"]);
    assert!(e.contains("--robots") && e.contains("at most 1000000"), "{e}");
    let e = refused(&["bench", "--robots", "10", "--plot", "x.txt"]);
    assert!(e.contains("--plot"), "{e}");
}

#[test]
fn an_io_error_is_said_once() {
    let e = fails(bin().args(["scenarios", "--check", "/nonexistent/f.toml"]).output().unwrap());
    assert_eq!(e.matches("os error 2").count(), 1, "{e}");
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map(|t| t.lines().count()).unwrap_or(0)
}

fn run_cmd(scenario: &Path, json: &Path, resume: bool) -> Command {
    let mut c = bin();
    c.args(["run", "--controller", "bound", "--trials", "400", "--threads", "1", "--scenario"])
        .arg(scenario)
        .arg("--json")
        .arg(json)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if resume {
        c.arg("--resume");
    }
    c
}

fn interrupt(child: &mut Child) {
    let ok = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
}

#[test]
#[cfg(unix)]
fn ctrl_c_says_what_is_kept_and_kill_9_never_loses_the_checkpoint() {
    let scenario = short_scenario();
    let json = tmp("cli-errors", "kills.json");
    let cp = PathBuf::from(format!("{}.partial.jsonl", json.display()));
    let _ = std::fs::remove_file(&cp);
    // Run until a few trials are in the checkpoint, then Ctrl-C.
    let mut child = run_cmd(&scenario, &json, false).spawn().unwrap();
    let t0 = Instant::now();
    while lines(&cp) < 4 {
        assert!(t0.elapsed() < Duration::from_secs(300), "no trials finished");
        std::thread::sleep(Duration::from_millis(20));
    }
    interrupt(&mut child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("interrupted:") && err.contains("trials kept in") && err.contains("--resume"),
        "{err}"
    );
    let kept = lines(&cp) - 1;
    assert!(kept >= 3, "{kept}");

    // kill -9 in the first milliseconds of a resume, many times: the trials stay.
    for delay_ms in 0..24u64 {
        let mut child = run_cmd(&scenario, &json, true).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms % 12));
        let _ = child.kill();
        let _ = child.wait();
        let text = std::fs::read_to_string(&cp).unwrap();
        let whole =
            text.lines().skip(1).filter(|l| serde_json::from_str::<serde_json::Value>(l).is_ok()).count();
        assert!(whole >= kept, "kill after {delay_ms} ms: {whole} of {kept} trials left");
    }
    // And the resume says what it found.
    let mut child = run_cmd(&scenario, &json, true).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    interrupt(&mut child);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("resuming: ") && err.contains("of 400 trials kept from"), "{err}");
}

#[test]
fn toio_decode_keeps_an_out_of_range_pitch_and_warns() {
    // Euler angles with pitch 91° (the spec says ±90°): decoded, and flagged on stderr.
    let out = bin()
        .args(["toio", "decode", "sensor", "03", "01", "00", "00", "5B", "00", "00", "00", "--compact"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let json = String::from_utf8_lossy(&out.stdout);
    assert!(json.contains("\"pitch\":91"), "{json}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning: pitch = 91 is outside the documented range"), "{err}");
}

/// A long trial shows that it runs before it ends: off a terminal a line on stderr every
/// `SPH_SWARM_PROGRESS_SECS` seconds counts the simulated control cycles.
#[test]
fn a_long_trial_reports_its_progress_before_it_ends() {
    let p = tmp("cli-errors", "walled.toml");
    // A wall across the whole field: the goal cannot be reached, the trial runs to its limit.
    std::fs::write(
        &p,
        "name = \"walled\"\ntime_limit = 1000.0\nfield = { width = 0.9, height = 0.9 }\n\
         start = { min = [0.05, 0.35], max = [0.25, 0.55] }\ngoal = { point = [0.75, 0.45] }\n\
         [[obstacles]]\ntype = \"box\"\ncentre = [0.5, 0.45]\nsize = [0.02, 0.9]\n",
    )
    .unwrap();
    let out = bin()
        .args(["run", "--scenario", p.to_str().unwrap(), "--controller", "bound", "--trials", "1"])
        // A tenth of a second: the 1,000 s trial takes longer than that in any build.
        .env("SPH_SWARM_PROGRESS_SECS", "0.1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let line =
        err.lines().find(|l| l.contains("control cycles simulated")).unwrap_or_else(|| panic!("{err}"));
    assert!(line.starts_with("run: 0 of 1 trials done, "), "{line}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("0/1"), "the trial fails at its limit");
}
