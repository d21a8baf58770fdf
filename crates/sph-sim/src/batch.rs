//! Batches of trials: many (scenario, controller) jobs × seeds, in parallel with rayon,
//! checkpointed so an interrupted run can resume, summarised into rows.
//!
//! Determinism: every trial builds its own world and controller from its seed and runs on
//! one thread, so results do not depend on the number of threads or on scheduling; rows
//! list trials in seed order.
//!
//! Checkpoints are JSON lines: a header `{"checkpoint": 1, "config": …}` and one
//! `{"job": j, "trial": k, "record": …}` per finished trial, appended and flushed as each
//! trial ends. The file is never truncated: a start or a resume writes the header and the
//! kept lines to a new file renamed over it, so a kill at any instant leaves a whole
//! checkpoint (at worst with a torn last line). Resuming checks the header's config against the new run's (a different
//! config is an error, never silently mixed), keeps every complete line (a torn last line
//! from an interruption is dropped) and runs only the missing trials. JSON round-trips every
//! float exactly, so a resumed run gives the same rows as an uninterrupted one.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::controllers::ControllerFactory;
use crate::error::SimError;
use crate::formation::FormationSummary;
use crate::profile::RobotProfile;
use crate::scenario::Scenario;
use crate::trial::{Trial, TrialOptions, TrialRecord};

/// One (scenario, controller) cell of a batch: what [`run_batch`] runs `trials` times.
#[doc(alias = "Job")]
pub struct BatchJob<'a> {
    /// The scenario's name in results.
    pub scenario_name: String,
    /// The scenario (with any command-line overrides already applied).
    pub scenario: Scenario,
    /// Builds the controller of each trial.
    pub controller: &'a dyn ControllerFactory,
}

/// Options shared by every job of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchOptions {
    /// Trials per job (paper: 50).
    pub trials: usize,
    /// Trial `k` uses seed `base_seed + k`.
    pub base_seed: u64,
    /// The robot model.
    pub profile: RobotProfile,
    /// Keep every robot's trajectory in the records.
    pub record_trajectory: bool,
}

/// One row of a results table: the summary of one [`BatchJob`], with its per-trial records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[doc(alias = "Row")]
pub struct TableRow {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Robot profile name.
    pub profile: String,
    /// Trials run.
    pub trials: usize,
    /// Valid trials (no NaN, nobody outside the walls, no controller error).
    pub valid_trials: usize,
    /// Successful trials.
    pub successes: usize,
    /// `successes / trials`.
    pub success_rate: f64,
    /// Mean time to goal over successful trials, s (`null` when none).
    pub mean_time_s: Option<f64>,
    /// Mean over trials of the mean path length per robot, m.
    pub mean_path_length_m: f64,
    /// Mean number of collision points the controller inferred per trial.
    pub mean_collision_points: f64,
    /// Mean number of true contact onsets per trial.
    pub mean_true_contacts: f64,
    /// Smallest inter-robot distance over all trials, m.
    pub min_inter_robot_distance_m: f64,
    /// Every trial, in seed order.
    pub records: Vec<TrialRecord>,
    /// Formation scenarios only: `mean_occupancy`, `mean_t90_s`, `mean_matched_error_m`,
    /// `mean_hausdorff_m`, … ([`FormationSummary`]), flattened into the row; absent from
    /// navigation rows.
    #[serde(flatten)]
    pub formation: Option<FormationSummary>,
}

impl TableRow {
    /// Summarise `records` (in seed order).
    pub fn summarise(scenario: &str, controller: &str, profile: &str, records: Vec<TrialRecord>) -> TableRow {
        let n = records.len();
        let successes = records.iter().filter(|r| r.success).count();
        let times: Vec<f64> = records.iter().filter(|r| r.success).filter_map(|r| r.time_to_goal_s).collect();
        let mean = |f: &dyn Fn(&TrialRecord) -> f64| {
            if n == 0 { 0.0 } else { records.iter().map(f).sum::<f64>() / n as f64 }
        };
        TableRow {
            scenario: scenario.to_owned(),
            controller: controller.to_owned(),
            profile: profile.to_owned(),
            trials: n,
            valid_trials: records.iter().filter(|r| r.valid).count(),
            successes,
            success_rate: if n == 0 { 0.0 } else { successes as f64 / n as f64 },
            mean_time_s: if times.is_empty() {
                None
            } else {
                Some(times.iter().sum::<f64>() / times.len() as f64)
            },
            mean_path_length_m: mean(&|r| r.mean_path_length_m),
            mean_collision_points: mean(&|r| r.collision_points_detected as f64),
            mean_true_contacts: mean(&|r| r.true_contacts as f64),
            min_inter_robot_distance_m: records
                .iter()
                .map(|r| r.min_inter_robot_distance_m)
                .fold(f64::INFINITY, f64::min),
            formation: FormationSummary::of(records.iter().filter_map(|r| r.formation.as_ref())),
            records,
        }
    }
}

/// Where to keep the checkpoint and whether to continue from it.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The checkpoint file (`FILE.partial.jsonl` by convention).
    pub path: PathBuf,
    /// Continue from an existing checkpoint instead of starting afresh.
    pub resume: bool,
}

impl Checkpoint {
    /// The conventional checkpoint path for results file `out`: `out.partial.jsonl`.
    pub fn path_for(out: &Path) -> PathBuf {
        let mut s = out.as_os_str().to_owned();
        s.push(".partial.jsonl");
        PathBuf::from(s)
    }
}

#[derive(Serialize, Deserialize)]
struct Line {
    job: usize,
    trial: usize,
    record: TrialRecord,
}

#[derive(Serialize, Deserialize)]
struct Header {
    checkpoint: u32,
    config: serde_json::Value,
}

/// What a checkpoint held when a run resumed from it ([`inspect_checkpoint`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CheckpointSummary {
    /// Whether the file existed.
    pub exists: bool,
    /// Whether it had a header (an empty file has none: nothing was finished).
    pub has_header: bool,
    /// Complete trial lines kept (duplicates counted once).
    pub trials_kept: usize,
    /// Lines that did not parse and are dropped (a torn last line from an interruption).
    pub lines_dropped: usize,
}

struct Loaded {
    done: HashMap<(usize, usize), TrialRecord>,
    summary: CheckpointSummary,
}

fn read_checkpoint(path: &Path, config: &serde_json::Value) -> Result<Loaded, SimError> {
    let mut summary = CheckpointSummary { exists: true, ..CheckpointSummary::default() };
    let file = File::open(path).map_err(|e| SimError::io(path, e))?;
    let mut lines = BufReader::new(file).lines();
    let bad = |m: String| SimError::Checkpoint { path: path.to_owned(), message: m };
    let Some(first) = lines.next() else { return Ok(Loaded { done: HashMap::new(), summary }) };
    let first = first.map_err(|e| SimError::io(path, e))?;
    let header: Header =
        serde_json::from_str(&first).map_err(|e| bad(format!("not a checkpoint header: {e}")))?;
    summary.has_header = true;
    if header.checkpoint != 1 {
        return Err(bad(format!("checkpoint version {} is not supported (expected 1)", header.checkpoint)));
    }
    if &header.config != config {
        return Err(bad(
            "belongs to a run with a different configuration; remove it or run without --resume".to_owned(),
        ));
    }
    let mut done = HashMap::new();
    for line in lines {
        let Ok(line) = line else {
            summary.lines_dropped += 1;
            break;
        };
        // A torn last line (interrupted write) does not parse: drop it and rerun that trial.
        match serde_json::from_str::<Line>(&line) {
            Ok(l) => {
                done.insert((l.job, l.trial), l.record);
            }
            Err(_) => summary.lines_dropped += 1,
        }
    }
    summary.trials_kept = done.len();
    Ok(Loaded { done, summary })
}

/// What a resume from the checkpoint at `path` under `config` would keep, without changing
/// the file (e.g. to tell the user before the run starts: "resuming: 17 of 50 trials kept").
///
/// # Errors
/// I/O errors; a first line that is not a checkpoint header; a header of another
/// configuration.
pub fn inspect_checkpoint(path: &Path, config: &serde_json::Value) -> Result<CheckpointSummary, SimError> {
    if !path.exists() {
        return Ok(CheckpointSummary::default());
    }
    Ok(read_checkpoint(path, config)?.summary)
}

/// The header and the kept lines of a checkpoint, as its file's bytes.
fn checkpoint_bytes(
    config: &serde_json::Value,
    done: &HashMap<(usize, usize), TrialRecord>,
) -> Result<Vec<u8>, SimError> {
    let mut out = serde_json::to_vec(&Header { checkpoint: 1, config: config.clone() })?;
    out.push(b'\n');
    let mut keys: Vec<_> = done.keys().copied().collect();
    keys.sort_unstable();
    for (job, trial) in keys {
        let l = Line { job, trial, record: done[&(job, trial)].clone() };
        out.extend(serde_json::to_vec(&l)?);
        out.push(b'\n');
    }
    Ok(out)
}

/// The configuration in the header of the checkpoint at `path`: `None` when the file does not
/// exist or is empty (e.g. to explain a mismatch more precisely than [`run_batch`] can before
/// resuming).
///
/// # Errors
/// I/O errors, or a first line that is not a checkpoint header.
pub fn checkpoint_config(path: &Path) -> Result<Option<serde_json::Value>, SimError> {
    if !path.exists() {
        return Ok(None);
    }
    let file = File::open(path).map_err(|e| SimError::io(path, e))?;
    let Some(first) = BufReader::new(file).lines().next() else { return Ok(None) };
    let first = first.map_err(|e| SimError::io(path, e))?;
    let header: Header = serde_json::from_str(&first).map_err(|e| SimError::Checkpoint {
        path: path.to_owned(),
        message: format!("not a checkpoint header: {e}"),
    })?;
    Ok(Some(header.config))
}

/// Run every job's trials (in parallel on the current rayon pool) and summarise them.
///
/// `config` describes the whole run (it is stored in the checkpoint header and must match
/// on resume). `on_trial` is called once per finished trial (resumed ones included), e.g.
/// to advance a progress bar.
///
/// # Errors
/// A controller that cannot be built, a placement failure, checkpoint I/O or mismatch.
pub fn run_batch(
    jobs: &[BatchJob<'_>],
    opts: &BatchOptions,
    config: &serde_json::Value,
    checkpoint: Option<&Checkpoint>,
    on_trial: &(dyn Fn() + Sync),
) -> Result<Vec<TableRow>, SimError> {
    run_batch_observed(jobs, opts, config, checkpoint, on_trial, &|| {})
}

/// [`run_batch`], also calling `on_cycle` after every control cycle of every trial (from the
/// threads that run them), so that a long trial can show its progress before it ends.
///
/// # Errors
/// As [`run_batch`].
pub fn run_batch_observed(
    jobs: &[BatchJob<'_>],
    opts: &BatchOptions,
    config: &serde_json::Value,
    checkpoint: Option<&Checkpoint>,
    on_trial: &(dyn Fn() + Sync),
    on_cycle: &(dyn Fn() + Sync),
) -> Result<Vec<TableRow>, SimError> {
    let total = jobs.len().checked_mul(opts.trials).filter(|&t| t <= crate::limits::MAX_TRIALS);
    let Some(total) = total else {
        return Err(SimError::Limit(format!(
            "{} jobs × {} trials exceeds the limit of {} trials per batch (every trial's record is kept \
             in memory; see docs/reliability.md): run fewer trials, or split the run by --seed",
            jobs.len(),
            opts.trials,
            crate::limits::MAX_TRIALS
        )));
    };
    if opts.base_seed.checked_add(opts.trials.saturating_sub(1) as u64).is_none() {
        return Err(SimError::Limit(format!(
            "base seed {} + {} trials overflows the 64-bit seed range: expected a base seed ≤ {}",
            opts.base_seed,
            opts.trials,
            u64::MAX - opts.trials.saturating_sub(1) as u64
        )));
    }
    let mut done = HashMap::new();
    let mut writer = None;
    if let Some(cp) = checkpoint {
        if cp.resume && cp.path.exists() {
            done = read_checkpoint(&cp.path, config)?.done;
        }
        // The file that holds results is never truncated: the header and the kept lines
        // (none when starting afresh) go to a new file renamed over it, so a kill at any
        // instant leaves either the old checkpoint or the new one, whole.
        write_atomic(&cp.path, &checkpoint_bytes(config, &done)?)?;
        let f = OpenOptions::new().append(true).open(&cp.path).map_err(|e| SimError::io(&cp.path, e))?;
        writer = Some(Mutex::new(f));
    }
    debug_assert!(done.len() <= total);
    for _ in 0..done.len() {
        on_trial();
    }
    let todo: Vec<(usize, usize)> = (0..jobs.len())
        .flat_map(|j| (0..opts.trials).map(move |k| (j, k)))
        .filter(|key| !done.contains_key(key))
        .collect();
    let fresh: Vec<((usize, usize), TrialRecord)> = todo
        .par_iter()
        .map(|&(j, k)| {
            let job = &jobs[j];
            let seed = opts.base_seed.wrapping_add(k as u64);
            let mut controller = job.controller.build(job.scenario.robots.count, seed)?;
            let topts =
                TrialOptions { profile: opts.profile, seed, record_trajectory: opts.record_trajectory };
            // As `run_trial`, one cycle at a time.
            let mut trial = Trial::new(&job.scenario, controller.as_mut(), &topts)?;
            while !trial.step().is_finished() {
                on_cycle();
            }
            let record = trial.finish();
            if let (Some(w), Some(cp)) = (&writer, checkpoint) {
                let line = serde_json::to_string(&Line { job: j, trial: k, record: record.clone() })?;
                let mut f = w.lock().map_err(|_| SimError::Checkpoint {
                    path: cp.path.clone(),
                    message: "writer poisoned".into(),
                })?;
                writeln!(f, "{line}").and_then(|_| f.flush()).map_err(|e| SimError::io(&cp.path, e))?;
            }
            on_trial();
            Ok(((j, k), record))
        })
        .collect::<Result<_, SimError>>()?;
    done.extend(fresh);
    let mut rows = Vec::with_capacity(jobs.len());
    for (j, job) in jobs.iter().enumerate() {
        let mut records = Vec::with_capacity(opts.trials);
        for k in 0..opts.trials {
            if let Some(r) = done.remove(&(j, k)) {
                records.push(r);
            }
        }
        rows.push(TableRow::summarise(
            &job.scenario_name,
            &job.controller.label(),
            opts.profile.name.as_str(),
            records,
        ));
    }
    Ok(rows)
}

/// Write `bytes` to `path` atomically: to a temporary file `.NAME.tmp.PID` in the same
/// directory, flushed to disk, then renamed over `path`. Temporary files of the same name
/// left by a process that no longer runs (killed during its write) are removed first.
///
/// # Errors
/// `path` is a directory, or any I/O error, naming the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    if path.is_dir() {
        return Err(SimError::io(
            path,
            std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory, expected a file name"),
        ));
    }
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    remove_stale_temporaries(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        SimError::io(path, e)
    })
}

/// Remove `dir/.NAME.tmp.PID` files whose process is gone (Linux: no `/proc/PID`; elsewhere
/// nothing is removed, as liveness cannot be told). Best effort: errors are ignored.
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let proc_ = Path::new("/proc/self");
    if !proc_.exists() {
        return;
    }
    let prefix = format!(".{name}.tmp.");
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(pid) = file.to_str().and_then(|f| f.strip_prefix(&prefix)) else { continue };
        let Ok(pid) = pid.parse::<u32>() else { continue };
        if pid != std::process::id() && !Path::new("/proc").join(pid.to_string()).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A batch's results document (the `--json` file of `sph-swarm table` and `run`):
/// `{"version", "config", "rows"}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[doc(alias = "Results")]
pub struct BatchResults {
    /// sph-sim version that wrote it.
    pub version: String,
    /// The run's configuration.
    pub config: serde_json::Value,
    /// One row per (scenario, controller).
    pub rows: Vec<TableRow>,
}
