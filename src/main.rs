//! `sph-swarm`: the command-line runner of the project.
//!
//! Subcommands are added as the simulator and the toio bridge land; for now it prints the
//! controllers' default parameters, so a user can see and copy every tunable value.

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
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Params { controller } => {
            let kind: ControllerKind = controller.parse()?;
            let params = ControllerParams::defaults_for(kind);
            println!("{}", serde_json::to_string_pretty(&params).context("serialising parameters")?);
        }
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
