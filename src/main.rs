//! `sph-swarm`: the command-line runner of the project.
//!
//! - `table`: the paper's Table I (four fields × five controllers) in simulation;
//! - `run`: one scenario with one controller, with results JSON and a Fig. 4 plot;
//! - `suite`: every scenario file of a directory × controllers, with intervals and failure
//!   causes;
//! - `scenarios`: list the built-in fields, check scenario files;
//! - `fields generate`: write generated, solvable scenario files (docs/fields.md);
//! - `bench`: controller step time against swarm size (Fig. 6), or with `--sim` the
//!   simulator's real-time factor on a field;
//! - `goal-plot`: the fraction of robots in the goal against time, from results files;
//! - `params`: a controller's default parameters, every tunable value with its default;
//! - `toio`: scan for toio Core Cubes, encode commands and decode notifications by hand.

mod cli {
    pub mod bench;
    pub mod fields;
    pub mod formation;
    pub mod goal_plot;
    pub mod plot;
    pub mod progress;
    pub mod realtime;
    pub mod sim;
    pub mod suite;
    pub mod toio;
}

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use sph_core::registry::{ControllerKind, ControllerParams};

/// SPH swarm control for obstacle-unaware navigation.
#[derive(Debug, Parser)]
#[command(name = "sph-swarm", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// The paper's Table I: four fields × five controllers, beside the paper's numbers.
    Table(cli::sim::TableArgs),
    /// One scenario, one controller.
    Run(cli::sim::RunArgs),
    /// Every scenario file of a directory with each controller: reachability with 95 % Wilson
    /// intervals, times and failures by cause, per family, per robot count and overall.
    Suite(cli::suite::SuiteArgs),
    /// List built-in scenarios, or check scenario files.
    Scenarios(cli::sim::ScenariosArgs),
    /// Generated fields: `fields generate` writes solvable scenario files.
    Fields(cli::fields::FieldsArgs),
    /// Controller step time against swarm size (paper Fig. 6).
    Bench(cli::bench::BenchArgs),
    /// The fraction of robots in the goal against time, from results files (large swarms).
    GoalPlot(cli::goal_plot::GoalPlotArgs),
    /// Print a controller's default parameters as JSON (every field, with its value).
    Params {
        /// Controller name: sph-obs, sph-obs-paper, sph, rvo, bound.
        #[arg(long, default_value = "sph-obs")]
        controller: String,
    },
    /// Talk to toio Core Cubes, or encode/decode their protocol by hand.
    Toio(cli::toio::ToioArgs),
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            std::process::ExitCode::FAILURE
        }
    }
}

/// The whole cause chain on one line, without a backtrace; a cause whose text the message
/// already holds (an I/O error quoted by its wrapper) is not repeated.
fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn run(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::Params { controller } => {
            let kind: ControllerKind = controller.parse()?;
            let params = ControllerParams::defaults_for(kind);
            println!("{}", serde_json::to_string_pretty(&params).context("serialising parameters")?);
        }
        Cmd::Toio(args) => cli::toio::run(args)?,
        Cmd::Table(a) => cli::sim::run_table(&a)?,
        Cmd::Run(a) => cli::sim::run_run(&a)?,
        Cmd::Suite(a) => cli::suite::run_suite(&a)?,
        Cmd::Scenarios(a) => cli::sim::run_scenarios(&a)?,
        Cmd::Fields(a) => cli::fields::run(&a)?,
        Cmd::Bench(a) => cli::bench::run_bench(&a)?,
        Cmd::GoalPlot(a) => cli::goal_plot::run(&a)?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        super::Cli::command().debug_assert();
    }
}
