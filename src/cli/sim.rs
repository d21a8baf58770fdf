//! The simulator subcommands: `table` (the paper's Table I), `run` (one scenario, one
//! controller) and `scenarios` (list and check scenario files), with the arguments and checks
//! the other subcommands share (`bench` is in [`super::bench`]).
//!
//! Results files are written atomically; `table` and `run` keep a checkpoint beside the
//! results file (`FILE.partial.jsonl`, one line per finished trial) and `--resume` continues
//! from it without redoing finished trials. Progress bars go to stderr, only on a terminal.

use core::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use sph_core::registry::ControllerKind;
use sph_sim::scenario::{BUILTIN_NAMES, LARGE_NAMES, TABLE_I_FIELDS};
use sph_sim::{
    BatchJob, BatchOptions, BatchResults, Checkpoint, ControllerSpec, ProfileName, RobotProfile, Scenario,
    TableRow, TrialOptions, paper, run_batch_observed, run_trial, write_atomic,
};

use super::plot;
use super::progress::BatchProgress;

/// Options shared by `table` and `run`: the robot model and physics overrides.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Robot profile: `ideal` (no lag, no latency) or `toio` (τ = 0.04 s, 0.15 s latency,
    /// quantised speeds and poses). Default: ideal for `table` and `suite`, the scenario's
    /// for `run`.
    #[arg(long)]
    pub profile: Option<String>,
    /// Override the robot–obstacle friction coefficient of every scenario.
    #[arg(long, allow_negative_numbers = true)]
    pub friction: Option<f32>,
    /// Override the profile's command latency, s. The compensator's nominal latency follows
    /// it (a deployment configures the latency of its link) unless `--nominal-latency` is given.
    #[arg(long, allow_negative_numbers = true)]
    pub latency: Option<f32>,
    /// The latency the controllers' latency compensator is configured with, s (default: the
    /// profile's nominal latency, toio 0.15, or `--latency`). A value different from the
    /// true latency studies a mis-configured deployment. Under compensation the SPH
    /// detector's ζ and I_thr follow this horizon by the link rule (0.15 s: ζ 0.4, I_thr 3),
    /// unless the scenario sets them.
    #[arg(long, allow_negative_numbers = true)]
    pub nominal_latency: Option<f32>,
    /// Link jitter, s: each command waits a further delay drawn uniformly from [0, J] on top of
    /// the latency, still in order (default 0: a fixed latency).
    #[arg(long, allow_negative_numbers = true)]
    pub jitter: Option<f32>,
    /// Probability that a command is lost on the link, in [0, 1); the robot keeps running its
    /// last command (default 0).
    #[arg(long, allow_negative_numbers = true)]
    pub loss: Option<f32>,
    /// Drive the controllers from the measured poses: no latency compensation (the scenario's
    /// `robots.compensate` is ignored), and the SPH detector keeps its own ζ and I_thr.
    #[arg(long)]
    pub no_compensation: bool,
    /// Send sph-obs's wheel speeds as they are: no overdrive of the compensator's wheel
    /// targets against the motor lag (docs/extensions.md §10; the baselines never get it).
    #[arg(long)]
    pub no_overdrive: bool,
    /// Override the physics substeps per 0.1 s control cycle.
    #[arg(long)]
    pub substeps: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `table`: the paper's Table I, four fields × five controllers.
#[derive(Debug, Clone, Args)]
pub struct TableArgs {
    /// Trials per cell (paper: 50).
    #[arg(long, default_value_t = 50)]
    pub trials: usize,
    /// Base seed: trial k uses seed + k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the summary rows as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write one Fig. 4 plot per cell into this directory (`<field>_<controller>.svg`), and
    /// its replay page (`<field>_<controller>.html`, docs/replay.md).
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Continue an interrupted run from its checkpoint (`<json or csv>.partial.jsonl`).
    #[arg(long)]
    pub resume: bool,
    /// Controllers (comma-separated; default all five).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Scenarios (comma-separated names or files; default the four Table I fields).
    #[arg(long, value_delimiter = ',')]
    pub scenarios: Vec<String>,
    /// A named set of scenarios instead: `formation` (the built-in formation fields, with
    /// rvo-assign in place of rvo unless --controllers says otherwise; docs/formation.md).
    #[arg(long, conflicts_with = "scenarios")]
    pub set: Option<String>,
    /// Robot model and physics overrides.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `run`: one scenario, one controller.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// A built-in scenario name or a path to a `.toml` file.
    #[arg(long)]
    pub scenario: String,
    /// Controller: sph-obs, sph-obs-paper, sph, rvo, bound, rvo-assign.
    #[arg(long)]
    pub controller: String,
    /// Trials.
    #[arg(long, default_value_t = 50)]
    pub trials: usize,
    /// Base seed: trial k uses seed + k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write results as JSON here (same `rows` form as `table`, one row).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw Fig. 4 (the first successful trial, else the first) to this `.svg` or `.png`.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Continue an interrupted run from `<json>.partial.jsonl`.
    #[arg(long)]
    pub resume: bool,
    /// Write the replay page of one trial (self-contained HTML, docs/replay.md) here.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// The trial `--replay` shows: index K in this run (seed = --seed + K).
    #[arg(long, default_value_t = 0, requires = "replay")]
    pub replay_trial: usize,
    /// Robot model and physics overrides.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `scenarios`: list the built-in scenarios, or check scenario files.
#[derive(Debug, Clone, Args)]
pub struct ScenariosArgs {
    /// Validate these files (non-zero exit if any is bad).
    #[arg(long, num_args = 1..)]
    pub check: Vec<PathBuf>,
}

pub(crate) fn parse_profile(s: &str) -> Result<ProfileName> {
    s.parse::<ProfileName>().map_err(anyhow::Error::from)
}

pub(crate) fn parse_controllers(names: &[String]) -> Result<Vec<ControllerKind>> {
    if names.is_empty() {
        return Ok(ControllerKind::ALL.to_vec());
    }
    names.iter().map(|n| n.parse::<ControllerKind>().map_err(anyhow::Error::from)).collect()
}

pub(crate) fn profile_for(model: &ModelArgs, name: ProfileName) -> RobotProfile {
    let mut p = name.profile();
    if let Some(l) = model.latency {
        p.latency = l;
        p.nominal_latency = l;
    }
    if let Some(l) = model.nominal_latency {
        p.nominal_latency = l;
    }
    if model.no_compensation {
        p.compensate = false;
    }
    if model.no_overdrive {
        p.overdrive = false;
    }
    if let Some(j) = model.jitter {
        p.latency_jitter = j;
    }
    if let Some(l) = model.loss {
        p.command_loss = l;
    }
    p
}

pub(crate) fn apply_overrides(s: &mut Scenario, model: &ModelArgs) -> Result<()> {
    // Each flag is checked under its own name before it reaches the profile or the scenario.
    for (flag, v) in [("--latency", model.latency), ("--nominal-latency", model.nominal_latency)] {
        if let Some(v) = v.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            bail!("{flag}: expected a latency ≥ 0 s, got {v}");
        }
    }
    if let Some(j) = model.jitter.filter(|j| !(j.is_finite() && *j >= 0.0)) {
        bail!("--jitter: expected a jitter ≥ 0 s, got {j}");
    }
    if let Some(l) = model.loss.filter(|l| !(l.is_finite() && (0.0..1.0).contains(l))) {
        bail!("--loss: expected a probability in [0, 1), got {l}");
    }
    if let Some(f) = model.friction.filter(|f| !(f.is_finite() && *f >= 0.0)) {
        bail!("--friction: expected a friction coefficient ≥ 0, got {f}");
    }
    if model.no_compensation {
        s.robots.compensate = None;
    }
    if model.nominal_latency.is_some() {
        s.robots.nominal_latency = None;
    }
    if let Some(f) = model.friction {
        s.physics.friction = f;
    }
    if let Some(n) = model.substeps {
        s.physics.substeps = n;
    }
    s.validate("command line").map_err(anyhow::Error::from)
}

/// Check an output path before the run, not after it: not a directory, its folder exists, and
/// (when `extensions` is not empty) it ends in one of them.
pub(crate) fn check_output(flag: &str, path: Option<&Path>, extensions: &[&str]) -> Result<()> {
    let Some(path) = path else { return Ok(()) };
    if path.is_dir() {
        bail!("{flag} {}: is a directory, expected a file name", path.display());
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        bail!("{flag} {}: the folder {} does not exist", path.display(), dir.display());
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !extensions.is_empty() && !extensions.iter().any(|e| e.eq_ignore_ascii_case(ext)) {
        bail!(
            "{flag} {}: expected a file ending in {}, got `{}`",
            path.display(),
            extensions.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(" or "),
            if ext.is_empty() { "no extension".to_owned() } else { format!(".{ext}") }
        );
    }
    Ok(())
}

/// Check the trial count and seed range of a batch before it starts.
fn check_trials(trials: usize, seed: u64, jobs: usize) -> Result<()> {
    if trials == 0 {
        bail!("--trials: expected at least 1 trial, got 0");
    }
    if jobs.saturating_mul(trials) > sph_sim::limits::MAX_TRIALS {
        bail!(
            "--trials {trials}: {jobs} jobs × {trials} trials exceeds the limit of {} trials per run (sph_sim::limits::MAX_TRIALS; every record stays in memory until the results are written): split the run by --seed",
            sph_sim::limits::MAX_TRIALS
        );
    }
    if seed.checked_add(trials as u64 - 1).is_none() {
        bail!(
            "--seed {seed}: trial k uses seed + k, which overflows 64 bits for {trials} trials; expected a seed ≤ {}",
            u64::MAX - (trials as u64 - 1)
        );
    }
    Ok(())
}

/// Say what a resume found in the checkpoint before the run starts.
fn report_resume(cp: &Checkpoint, config: &serde_json::Value, total: usize) -> Result<()> {
    let found = sph_sim::inspect_checkpoint(&cp.path, config)?;
    let at = cp.path.display();
    if !found.exists {
        eprintln!("resuming: no checkpoint at {at}, starting from the first trial");
    } else if !found.has_header {
        eprintln!(
            "resuming: the checkpoint {at} is empty (nothing was finished), starting from the first trial"
        );
    } else {
        eprintln!("resuming: {} of {total} trials kept from {at}", found.trials_kept);
    }
    if found.lines_dropped > 0 {
        eprintln!(
            "resuming: dropped {} unreadable line(s) of {at} (a write cut short); those trials run again",
            found.lines_dropped
        );
    }
    Ok(())
}

/// Trials finished by the running batch, for the Ctrl-C message.
static FINISHED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// On Ctrl-C, say how many trials the checkpoint keeps and how to resume, then exit 130 (the
/// checkpoint is flushed after every trial; a line cut short is dropped on resume).
fn on_interrupt(checkpoint: Option<PathBuf>, total: usize) {
    let _ = ctrlc::set_handler(move || {
        let n = FINISHED.load(std::sync::atomic::Ordering::SeqCst);
        match &checkpoint {
            Some(p) => eprintln!(
                "\ninterrupted: {n} of {total} trials kept in {}; run the same command with --resume to continue",
                p.display()
            ),
            None => eprintln!(
                "\ninterrupted: {n} of {total} trials finished, none kept (no --json or --csv file, so no checkpoint)"
            ),
        }
        std::process::exit(130);
    });
}

pub(crate) fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 {
            bail!("--threads must be at least 1");
        }
        b = b.num_threads(t);
    }
    b.build().context("starting the thread pool")
}

/// The jobs of a batch command (`table`, `run`, `suite`): (name, scenario, controller) per
/// job, the profile, the trials per job and the base seed.
pub(crate) struct Plan {
    pub(crate) specs: Vec<(String, Scenario, ControllerSpec)>,
    pub(crate) profile: RobotProfile,
    pub(crate) trials: usize,
    pub(crate) seed: u64,
}

impl Plan {
    /// The run's configuration: stored in the checkpoint header and the results file.
    pub(crate) fn config(&self, command: &str) -> serde_json::Value {
        serde_json::json!({
            "command": command,
            "sim_version": sph_sim::VERSION,
            "trials": self.trials,
            "base_seed": self.seed,
            "profile": self.profile,
            "jobs": self.specs.iter().map(|(name, s, c)| serde_json::json!({
                "scenario": name,
                "scenario_definition": s,
                "controller": c.kind.name(),
                "params": c.params,
            })).collect::<Vec<_>>(),
        })
    }

    /// Run the jobs under `config` with a progress bar (`command` its label), checkpointed
    /// beside `checkpoint_of`; returns the rows and the wall time, s.
    pub(crate) fn run(
        &self,
        config: &serde_json::Value,
        command: &str,
        checkpoint_of: Option<&Path>,
        resume: bool,
        threads: Option<usize>,
    ) -> Result<(Vec<TableRow>, f64)> {
        let jobs: Vec<BatchJob<'_>> = self
            .specs
            .iter()
            .map(|(name, s, c)| BatchJob { scenario_name: name.clone(), scenario: s.clone(), controller: c })
            .collect();
        let cp = checkpoint_of.map(|p| Checkpoint { path: Checkpoint::path_for(p), resume });
        if resume && cp.is_none() {
            bail!("--resume needs a results file (--json or --csv) whose checkpoint to continue");
        }
        let opts = BatchOptions {
            trials: self.trials,
            base_seed: self.seed,
            profile: self.profile,
            record_trajectory: false,
        };
        check_trials(self.trials, self.seed, jobs.len())?;
        let total = jobs.len() * self.trials;
        if let Some(cp) = cp.as_ref().filter(|c| c.resume) {
            report_resume(cp, config, total)?;
        }
        FINISHED.store(0, std::sync::atomic::Ordering::SeqCst);
        on_interrupt(cp.as_ref().map(|c| c.path.clone()), total);
        let bar = BatchProgress::new(total, command);
        let t0 = Instant::now();
        let tick = || {
            FINISHED.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            bar.trial();
        };
        let cycle = || bar.cycle();
        let rows = pool(threads)?
            .install(|| run_batch_observed(&jobs, &opts, config, cp.as_ref(), &tick, &cycle))?;
        bar.finish();
        Ok((rows, t0.elapsed().as_secs_f64()))
    }

    /// Re-run the plotted trial of each row with its trajectory (deterministic: same seed,
    /// same result) and draw it.
    fn plot_row(&self, row: &TableRow, path: &Path, replay_path: Option<&Path>) -> Result<()> {
        let Some((_, scenario, spec)) =
            self.specs.iter().find(|(n, _, c)| *n == row.scenario && c.kind.name() == row.controller)
        else {
            return Ok(());
        };
        let Some(pick) = row.records.iter().find(|r| r.success).or(row.records.first()) else {
            return Ok(());
        };
        let mut c = sph_sim::ControllerFactory::build(spec, scenario.robots.count, pick.seed)?;
        let rec = run_trial(
            scenario,
            c.as_mut(),
            &TrialOptions { profile: self.profile, seed: pick.seed, record_trajectory: true },
        )?;
        let title = format!(
            "{} / {} / {} / seed {}: {}",
            row.scenario,
            row.controller,
            self.profile.name,
            pick.seed,
            match rec.time_to_goal_s {
                Some(t) if rec.success => format!("goal in {t:.1} s"),
                _ => "no success".to_owned(),
            }
        );
        plot::write_trajectories(path, scenario, &rec, &title)?;
        if let Some(html) = replay_path {
            plot::write_replay(html, &row.scenario, scenario, spec, self.profile, pick.seed)?;
        }
        Ok(())
    }
}

fn write_results(path: &Path, config: &serde_json::Value, rows: &[TableRow]) -> Result<()> {
    let doc =
        BatchResults { version: sph_sim::VERSION.to_owned(), config: config.clone(), rows: rows.to_vec() };
    let text = serde_json::to_string_pretty(&doc).context("encoding results")?;
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

fn csv_text(rows: &[TableRow]) -> String {
    let mut s = String::from(
        "scenario,controller,profile,trials,valid_trials,successes,success_rate,mean_time_s,mean_path_length_m,mean_collision_points,mean_true_contacts,min_inter_robot_distance_m,paper_successes,paper_trials,paper_mean_time_s\n",
    );
    for r in rows {
        let p = paper::table_i(&r.controller, &r.scenario)
            .or_else(|| paper::table_ii(&r.controller, &r.scenario));
        let opt = |v: Option<f64>| v.map(|t| format!("{t:.4}")).unwrap_or_default();
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.4},{},{:.4},{:.3},{:.3},{:.5},{},{},{}",
            r.scenario,
            r.controller,
            r.profile,
            r.trials,
            r.valid_trials,
            r.successes,
            r.success_rate,
            opt(r.mean_time_s),
            r.mean_path_length_m,
            r.mean_collision_points,
            r.mean_true_contacts,
            r.min_inter_robot_distance_m,
            p.map(|p| p.successes.to_string()).unwrap_or_default(),
            p.map(|p| p.trials.to_string()).unwrap_or_default(),
            opt(p.and_then(|p| p.mean_time_s)),
        );
    }
    s
}

fn cell(successes: usize, trials: usize, time: Option<f64>) -> String {
    let pct = if trials == 0 { 0.0 } else { 100.0 * successes as f64 / trials as f64 };
    match time {
        Some(t) => format!("{successes}/{trials} {pct:.0}% {t:.2}s"),
        None => format!("{successes}/{trials} {pct:.0}%"),
    }
}

/// The table in the paper's layout: one line per controller with our result and one with
/// the paper's, one column per field.
pub fn format_table(
    rows: &[TableRow],
    fields: &[String],
    controllers: &[ControllerKind],
    heading: &str,
) -> String {
    let mut s = String::new();
    let w = 22;
    let _ = write!(s, "{heading}\n{:<22}", "");
    for f in fields {
        let _ = write!(s, "{f:>w$}");
    }
    s.push('\n');
    for k in controllers {
        for (label, is_paper) in [("ours", false), ("paper", true)] {
            let _ = write!(s, "{:<15}{label:<7}", if is_paper { "" } else { k.name() });
            for f in fields {
                let text = if is_paper {
                    paper::table_i(k.name(), f)
                        .or_else(|| paper::table_ii(k.name(), f))
                        .map(|p| cell(p.successes as usize, p.trials as usize, p.mean_time_s))
                        .unwrap_or_else(|| "-".to_owned())
                } else {
                    rows.iter()
                        .find(|r| r.scenario == *f && r.controller == k.name())
                        .map(|r| {
                            let c = cell(r.successes, r.trials, r.mean_time_s);
                            if r.valid_trials < r.trials {
                                format!("{c} ({} inval.)", r.trials - r.valid_trials)
                            } else {
                                c
                            }
                        })
                        .unwrap_or_else(|| "-".to_owned())
                };
                let _ = write!(s, "{text:>w$}");
            }
            s.push('\n');
        }
    }
    s
}

fn load_scenario(name: &str) -> Result<(String, Scenario)> {
    let s = Scenario::load(name)?;
    let label = if BUILTIN_NAMES.contains(&name) { name.to_owned() } else { s.name.clone() };
    Ok((label, s))
}

/// `table`: run the paper's Table I and print it beside the paper's numbers.
pub fn run_table(args: &TableArgs) -> Result<()> {
    check_output("--json", args.json.as_deref(), &[])?;
    check_output("--csv", args.csv.as_deref(), &[])?;
    if let Some(dir) = args.plots.as_deref().filter(|d| d.exists() && !d.is_dir()) {
        bail!("--plots {}: expected a directory, got a file", dir.display());
    }
    let profile_name =
        args.model.profile.as_deref().map(parse_profile).transpose()?.unwrap_or(ProfileName::Ideal);
    let profile = profile_for(&args.model, profile_name);
    let formation_set = super::formation::is_formation_set(args.set.as_deref())?;
    let controllers = if formation_set && args.controllers.is_empty() {
        ControllerKind::FORMATION.to_vec()
    } else {
        parse_controllers(&args.controllers)?
    };
    let names: Vec<String> = if formation_set {
        sph_sim::scenario::FORMATION_FIELDS.iter().map(|s| s.to_string()).collect()
    } else if args.scenarios.is_empty() {
        TABLE_I_FIELDS.iter().map(|s| s.to_string()).collect()
    } else {
        args.scenarios.clone()
    };
    let mut specs = Vec::new();
    let mut fields = Vec::new();
    for name in &names {
        let (label, mut s) = load_scenario(name)?;
        apply_overrides(&mut s, &args.model)?;
        fields.push(label.clone());
        for &k in &controllers {
            let spec = ControllerSpec::for_scenario(k, &s, name)?.for_profile(&s, &profile)?;
            specs.push((label.clone(), s.clone(), spec));
        }
    }
    let plan = Plan { specs, profile, trials: args.trials, seed: args.seed };
    let cp_base = args.json.as_deref().or(args.csv.as_deref());
    let config = plan.config("table");
    let (rows, secs) = plan.run(&config, "table", cp_base, args.resume, args.model.threads)?;
    let heading = format!(
        "Table I: {} trials per cell, seeds {}..{}, profile {} (ours; wall time {secs:.1} s)",
        args.trials,
        args.seed,
        args.seed.saturating_add(args.trials.saturating_sub(1) as u64),
        profile.name
    );
    print!("{}", format_table(&rows, &fields, &controllers, &heading));
    print!("{}", super::formation::format_formation(&rows));
    finish(&config, &rows, args.json.as_deref(), args.csv.as_deref(), cp_base)?;
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for r in &rows {
            let html = dir.join(format!("{}_{}.html", r.scenario, r.controller));
            plan.plot_row(r, &dir.join(format!("{}_{}.svg", r.scenario, r.controller)), Some(&html))?;
        }
    }
    Ok(())
}

fn finish(
    config: &serde_json::Value,
    rows: &[TableRow],
    json: Option<&Path>,
    csv: Option<&Path>,
    cp_base: Option<&Path>,
) -> Result<()> {
    if let Some(p) = json {
        write_results(p, config, rows)?;
    }
    if let Some(p) = csv {
        write_atomic(p, csv_text(rows).as_bytes())?;
    }
    // The results are safely written: the checkpoint is no longer needed.
    if let Some(base) = cp_base {
        let cp = Checkpoint::path_for(base);
        if cp.exists() {
            std::fs::remove_file(&cp).with_context(|| format!("removing {}", cp.display()))?;
        }
    }
    Ok(())
}

/// `run`: one scenario and one controller.
pub fn run_run(args: &RunArgs) -> Result<()> {
    check_output("--json", args.json.as_deref(), &[])?;
    check_output("--plot", args.plot.as_deref(), &["svg", "png"])?;
    check_output("--replay", args.replay.as_deref(), &["html", "htm"])?;
    if args.replay.is_some() && args.replay_trial >= args.trials {
        bail!("--replay-trial {} is not a trial of this run (0..{})", args.replay_trial, args.trials);
    }
    let kind: ControllerKind = args.controller.parse()?;
    let (label, mut s) = load_scenario(&args.scenario)?;
    apply_overrides(&mut s, &args.model)?;
    let profile_name =
        args.model.profile.as_deref().map(parse_profile).transpose()?.unwrap_or(s.robots.profile);
    let profile = profile_for(&args.model, profile_name);
    let spec = ControllerSpec::for_scenario(kind, &s, &args.scenario)?.for_profile(&s, &profile)?;
    let plan = Plan { specs: vec![(label.clone(), s, spec)], profile, trials: args.trials, seed: args.seed };
    let config = plan.config("run");
    let (rows, secs) = plan.run(&config, "run", args.json.as_deref(), args.resume, args.model.threads)?;
    let heading = format!(
        "{label} / {kind} / profile {}: {} trials (wall time {secs:.1} s)",
        profile.name, args.trials
    );
    print!("{}", format_table(&rows, &[label], &[kind], &heading));
    if let Some(r) = rows.first() {
        println!(
            "mean path {:.3} m, mean collision points {:.1}, mean true contacts {:.1}, min inter-robot distance {:.4} m",
            r.mean_path_length_m, r.mean_collision_points, r.mean_true_contacts, r.min_inter_robot_distance_m
        );
    }
    print!("{}", super::formation::format_formation(&rows));
    finish(&config, &rows, args.json.as_deref(), None, args.json.as_deref())?;
    if let (Some(path), Some(row)) = (&args.plot, rows.first()) {
        plan.plot_row(row, path, None)?;
    }
    if let (Some(path), Some((label, s, spec))) = (&args.replay, plan.specs.first()) {
        plot::write_replay(path, label, s, spec, profile, args.seed + args.replay_trial as u64)?;
    }
    Ok(())
}

/// `scenarios`: list built-ins, or validate files.
pub fn run_scenarios(args: &ScenariosArgs) -> Result<()> {
    if args.check.is_empty() {
        for name in BUILTIN_NAMES.iter().chain(LARGE_NAMES) {
            let s = Scenario::builtin(name)?;
            println!(
                "{name:<18} {:.1} × {:.1} m, {} obstacles, {} robots, profile {}: {}",
                s.field.width,
                s.field.height,
                s.obstacles.len(),
                s.robots.count,
                s.robots.profile,
                s.description
            );
        }
        return Ok(());
    }
    let mut bad = 0;
    for path in &args.check {
        match Scenario::from_file(path) {
            Ok(s) => println!(
                "ok: {} ({}, {} obstacles{})",
                path.display(),
                s.name,
                s.obstacles.len(),
                super::formation::targets_note(&s)
            ),
            Err(e) => {
                eprintln!("error: {e}");
                bad += 1;
            }
        }
    }
    if bad > 0 {
        bail!("{bad} of {} scenario files are invalid", args.check.len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_format_has_paper_numbers() {
        let rows = vec![TableRow::summarise("entry", "bound", "ideal", vec![])];
        let t = format_table(&rows, &["entry".into(), "barricade".into()], &[ControllerKind::Bound], "h");
        assert!(t.contains("50/50 100% 22.73s"), "{t}");
        assert!(t.contains("37/50 74% 41.34s"), "{t}");
        assert!(t.contains("0/0 0%"), "{t}");
        let csv = csv_text(&rows);
        assert_eq!(csv.lines().count(), 2);
        assert!(csv.lines().nth(1).unwrap().ends_with(",50,50,22.7300"), "{csv}");
    }
}
