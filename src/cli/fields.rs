//! The `fields` subcommand: `fields generate` writes generated scenario files
//! ([`sph_sim::fieldgen`]; docs/fields.md).

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use clap::{Args, Subcommand};
use sph_sim::fieldgen::{self, FamilySet};

/// `fields`: generated fields.
#[derive(Debug, Clone, Args)]
pub struct FieldsArgs {
    #[command(subcommand)]
    pub cmd: FieldsCmd,
}

/// The `fields` subcommands.
#[derive(Debug, Clone, Subcommand)]
pub enum FieldsCmd {
    /// Write COUNT solvable scenario files of a family (field i: seed SEED + i) into OUT.
    Generate(GenerateArgs),
}

/// `fields generate`.
#[derive(Debug, Clone, Args)]
pub struct GenerateArgs {
    /// walls, pockets, forest, maze, mixed, or all (round-robin over the five).
    #[arg(long)]
    pub family: String,
    /// How many fields.
    #[arg(long, default_value_t = 1)]
    pub count: usize,
    /// Generator seed of the first field; field i uses SEED + i (bands: 0–199 develop,
    /// 10000–10199 held out).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory (created if missing); files are `<family>-<seed>.toml`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `fields`.
pub fn run(args: &FieldsArgs) -> Result<()> {
    match &args.cmd {
        FieldsCmd::Generate(a) => generate(a),
    }
}

fn generate(a: &GenerateArgs) -> Result<()> {
    let families: FamilySet = a.family.parse().map_err(|e: String| anyhow!("--family: {e}"))?;
    if a.count == 0 {
        anyhow::bail!("--count: expected at least 1 field, got 0");
    }
    if a.out.exists() && !a.out.is_dir() {
        anyhow::bail!("--out {}: expected a directory, but it is a file", a.out.display());
    }
    let fields = fieldgen::generate_set(families, a.count, a.seed)?;
    let paths =
        fieldgen::write::write_all(&a.out, fields.iter().map(|f| (f.file_name.as_str(), f.text.as_str())))?;
    for (f, p) in fields.iter().zip(&paths) {
        let g = f.scenario.generated.as_ref();
        println!(
            "{}: {} robots, {:.2} × {:.2} m, {} obstacles, shortest path {:.3} m{}",
            p.display(),
            f.scenario.robots.count,
            f.scenario.field.width,
            f.scenario.field.height,
            f.scenario.obstacles.len(),
            g.map_or(0.0, |g| g.shortest_path_m),
            if g.is_some_and(|g| g.needs_retreat) { ", needs retreat" } else { "" }
        );
    }
    eprintln!("wrote {} fields into {}", paths.len(), a.out.display());
    Ok(())
}
