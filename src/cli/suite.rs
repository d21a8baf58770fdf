//! `suite`: every scenario file of a directory × controllers × trials, through the same
//! batch machinery as `table` (seeds, progress bar, checkpoint and `--resume`, atomic
//! results), summarised by `sph_sim::suite`: per family, per robot count and overall, with
//! 95 % Wilson intervals, time ratios and failures by cause.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use sph_core::registry::ControllerKind;
use sph_sim::suite::{FieldEntry, SuiteResults, changed_files, load_fields, summarise};
use sph_sim::{Checkpoint, ControllerSpec, ProfileName, checkpoint_config, write_atomic};

use super::sim::{ModelArgs, Plan, apply_overrides, parse_controllers, parse_profile, profile_for};

/// `suite`: every field file of a directory with each controller.
#[derive(Debug, Clone, Args)]
pub struct SuiteArgs {
    /// Directory of scenario files: every `*.toml` in it (not in subdirectories), run in
    /// file-name order. Every file is validated first; any bad file stops the suite.
    #[arg(long)]
    pub fields: PathBuf,
    /// Controllers (repeatable or comma-separated; default sph-obs).
    #[arg(long = "controller", visible_alias = "controllers", value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Trials per field and controller.
    #[arg(long, default_value_t = 5)]
    pub trials: usize,
    /// Base seed: trial k of every field uses seed + k.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the results (config, summary, rows with every record) as JSON here; the
    /// checkpoint is `<json>.partial.jsonl`.
    #[arg(long)]
    pub json: PathBuf,
    /// Write one line per (family, controller) as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw reachability by family with 95 % intervals to this `.svg` or `.png`.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Continue an interrupted suite from `<json>.partial.jsonl` (refused if any field file
    /// changed since).
    #[arg(long)]
    pub resume: bool,
    /// Robot model (default profile: ideal) and physics overrides.
    #[command(flatten)]
    pub model: ModelArgs,
}

fn check_plot_path(path: &Path) -> Result<()> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("svg" | "png") => Ok(()),
        _ => bail!("--plot {}: expected a .svg or .png file", path.display()),
    }
}

/// The controllers in the order given, without repeats (default sph-obs).
fn controllers(names: &[String]) -> Result<Vec<ControllerKind>> {
    if names.is_empty() {
        return Ok(vec![ControllerKind::SphObs]);
    }
    let mut out: Vec<ControllerKind> = Vec::new();
    for k in parse_controllers(names)? {
        if !out.contains(&k) {
            out.push(k);
        }
    }
    Ok(out)
}

/// `suite`: run it, print the summary, write the results.
pub fn run_suite(args: &SuiteArgs) -> Result<()> {
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    if let Some(p) = &args.plot {
        check_plot_path(p)?;
    }
    super::sim::check_output("--json", Some(&args.json), &[])?;
    let kinds = controllers(&args.controllers)?;
    let names: Vec<String> = kinds.iter().map(|k| k.name().to_owned()).collect();
    let profile_name =
        args.model.profile.as_deref().map(parse_profile).transpose()?.unwrap_or(ProfileName::Ideal);
    let profile = profile_for(&args.model, profile_name);
    let fields = load_fields(&args.fields)?;
    let mut specs = Vec::with_capacity(fields.len() * kinds.len());
    for f in &fields {
        let origin = args.fields.join(&f.file).display().to_string();
        let mut s = f.scenario.clone();
        apply_overrides(&mut s, &args.model).with_context(|| origin.clone())?;
        for &k in &kinds {
            let spec = ControllerSpec::for_scenario(k, &s, &origin)?.for_profile(&s, &profile)?;
            specs.push((f.name.clone(), s.clone(), spec));
        }
    }
    let plan = Plan { specs, profile, trials: args.trials, seed: args.seed };
    let entries: Vec<FieldEntry> = fields.iter().map(FieldEntry::of).collect();
    let mut config = plan.config("suite");
    if let Some(obj) = config.as_object_mut() {
        obj.insert("controllers".into(), serde_json::json!(names));
        obj.insert("fields_dir".into(), serde_json::json!(args.fields.display().to_string()));
        obj.insert("files".into(), serde_json::to_value(&entries)?);
    }
    let cp = Checkpoint::path_for(&args.json);
    if args.resume
        && let Some(old) = checkpoint_config(&cp)?
    {
        let old_files: Vec<FieldEntry> =
            old.get("files").cloned().map(serde_json::from_value).transpose()?.unwrap_or_default();
        let changed = changed_files(&old_files, &entries);
        if !changed.is_empty() {
            bail!(
                "{}: the field files changed since this checkpoint was made, so its results cannot be resumed:\n  {}\nremove the checkpoint or run without --resume",
                cp.display(),
                changed.join("\n  ")
            );
        }
    }
    let (rows, secs) = plan.run(&config, "suite", Some(&args.json), args.resume, args.model.threads)?;
    let (rows, summary) = summarise(&fields, &names, rows)?;
    let total = fields.len() * kinds.len() * args.trials;
    println!(
        "suite {}: {} fields × {} controllers × {} trials = {total} trials, seeds {}..{}, profile {} (wall time {secs:.1} s, {:.1} trials/s)",
        args.fields.display(),
        fields.len(),
        kinds.len(),
        args.trials,
        args.seed,
        args.seed + args.trials.saturating_sub(1) as u64,
        profile.name,
        total as f64 / secs.max(1e-9)
    );
    print!("{}", summary.format_table());
    let doc = SuiteResults { version: sph_sim::VERSION.to_owned(), config, summary, rows };
    let text = serde_json::to_string_pretty(&doc).context("encoding results")?;
    write_atomic(&args.json, text.as_bytes())?;
    if let Some(p) = &args.csv {
        write_atomic(p, doc.summary.csv(profile.name.as_str()).as_bytes())?;
    }
    if let Some(p) = &args.plot {
        let title =
            format!("Reachability by family ({} trials per field, profile {})", args.trials, profile.name);
        let svg = sph_sim::plot_suite::reachability_svg(&doc.summary, &title);
        sph_sim::plot::write_plot(p, &svg).with_context(|| format!("writing plot {}", p.display()))?;
    }
    // The results are safely written: the checkpoint is no longer needed.
    if cp.exists() {
        std::fs::remove_file(&cp).with_context(|| format!("removing {}", cp.display()))?;
    }
    Ok(())
}
