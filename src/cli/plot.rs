//! Plot files for the `sim` subcommands: Fig. 4 (trajectories) and Fig. 6 (step time
//! against swarm size), as SVG or PNG by the file's extension.

use std::path::Path;

use anyhow::{Context, Result};
use sph_sim::bench::BenchRow;
use sph_sim::plot::{Series, scaling_svg, trajectories_svg, write_plot};
use sph_sim::replay::{DEFAULT_FRAME_BUDGET, PageInfo, page, record_trial};
use sph_sim::{
    ControllerFactory, ControllerSpec, RobotProfile, Scenario, TrialOptions, TrialRecord, write_atomic,
};

/// Write Fig. 4 for one trial (`record` should carry its trajectory) to `path`
/// (`.svg` or `.png`).
pub fn write_trajectories(path: &Path, scenario: &Scenario, record: &TrialRecord, title: &str) -> Result<()> {
    let svg = if scenario.formation.is_some() {
        sph_sim::plot_formation::formation_svg(scenario, record, title, 600.0)?
    } else {
        trajectories_svg(scenario, record, title, 600.0)
    };
    write_plot(path, &svg).with_context(|| format!("writing plot {}", path.display()))
}

/// Re-run the trial of `seed` (deterministic: the same record as in the batch) with a
/// recorder and write its replay page to `path` atomically.
pub fn write_replay(
    path: &Path,
    label: &str,
    scenario: &Scenario,
    spec: &ControllerSpec,
    profile: RobotProfile,
    seed: u64,
) -> Result<()> {
    let mut c = ControllerFactory::build(spec, scenario.robots.count, seed)?;
    let opts = TrialOptions { profile, seed, record_trajectory: false };
    let (rec, recording) = record_trial(scenario, c.as_mut(), &opts, DEFAULT_FRAME_BUDGET)?;
    let controller = spec.kind.name();
    let profile_name = profile.name.to_string();
    let title = format!("{label} / {controller} / {profile_name} / seed {seed}");
    let info = PageInfo { title: &title, scenario: label, controller, profile: &profile_name };
    let html = page(scenario, &rec, &recording, &info);
    write_atomic(path, html.as_bytes()).with_context(|| format!("writing replay {}", path.display()))
}

/// A series of Fig. 6: controller name and thread count.
type SeriesKey = (String, usize);

/// Write Fig. 6 from benchmark rows (one line per controller and thread count) to `path`.
pub fn write_scaling(path: &Path, rows: &[BenchRow]) -> Result<()> {
    let mut by: Vec<(SeriesKey, Vec<(f64, f64)>)> = Vec::new();
    for r in rows {
        let key = (r.controller.clone(), r.threads);
        match by.iter_mut().find(|(k, _)| *k == key) {
            Some((_, pts)) => pts.push((r.robots as f64, r.median_step_s)),
            None => by.push((key, vec![(r.robots as f64, r.median_step_s)])),
        }
    }
    by.sort_by(|a, b| a.0.cmp(&b.0));
    let series: Vec<Series> = by
        .into_iter()
        .map(|((c, t), mut points)| {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series { label: format!("{c} ({t} thr)"), points }
        })
        .collect();
    let svg = scaling_svg(&series, "Controller step time vs swarm size (cf. paper Fig. 6)");
    write_plot(path, &svg).with_context(|| format!("writing plot {}", path.display()))
}
