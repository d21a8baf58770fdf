//! `goal-plot`: the fraction of robots in the goal against time, one line per field and
//! controller, from `run`/`table` results files (sph_sim::plot_goal; docs/scale.md §7).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use sph_sim::BatchResults;
use sph_sim::plot_goal::{GoalSeries, goal_fraction_svg, goal_series};

/// `goal-plot` options.
#[derive(Debug, Clone, Args)]
pub struct GoalPlotArgs {
    /// Results files (`run --json` or `table --json`) of fields with at least 100 robots.
    #[arg(required = true)]
    pub results: Vec<PathBuf>,
    /// Write the plot here (`.svg`, or `.png`).
    #[arg(long)]
    pub out: PathBuf,
    /// The plot's title.
    #[arg(long, default_value = "Fraction of robots in the goal")]
    pub title: String,
}

/// Read the results files and draw every row that recorded the goal fraction.
pub fn run(args: &GoalPlotArgs) -> Result<()> {
    super::sim::check_output("--out", Some(&args.out), &["svg", "png"])?;
    let mut series: Vec<GoalSeries> = Vec::new();
    for path in &args.results {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let doc: BatchResults = serde_json::from_str(&text).with_context(|| {
            format!("{}: expected a results file of `run --json` or `table --json`", path.display())
        })?;
        for row in &doc.rows {
            // Samples are every 10 control cycles of 0.1 s, every controller's default period
            // (the large fields override none).
            if let Some(s) = goal_series(row, 0.1) {
                println!(
                    "{}: final fraction {:.3}, time to 95 % {}",
                    s.label,
                    s.fraction.last().copied().unwrap_or(0.0),
                    s.time_to_95_s.map_or_else(|| "never".to_owned(), |t| format!("{t:.1} s (mean)"))
                );
                series.push(s);
            }
        }
    }
    if series.is_empty() {
        bail!(
            "no row of {} recorded the goal fraction: expected trials of at least {} robots",
            args.results.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
            sph_sim::trial::GOAL_FRACTION_MIN_ROBOTS
        );
    }
    sph_sim::plot::write_plot(&args.out, &goal_fraction_svg(&series, &args.title))?;
    Ok(())
}
