//! `sph-swarm`: the command-line runner of the project.
//!
//! - `params`: a controller's default parameters, every tunable value with its default;
//! - `toio`: scan for toio Core Cubes, encode commands and decode notifications by hand.

mod cli {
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
            // The whole cause chain on one line each, without a backtrace.
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::Params { controller } => {
            let kind: ControllerKind = controller.parse()?;
            let params = ControllerParams::defaults_for(kind);
            println!("{}", serde_json::to_string_pretty(&params).context("serialising parameters")?);
        }
        Cmd::Toio(args) => cli::toio::run(args)?,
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
