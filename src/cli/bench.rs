//! `sph-swarm bench`: the controller step against swarm size at a fixed density (paper Fig. 6,
//! docs/scale.md §2), with peak memory per robot; `--sim` hands over to the simulator's
//! real-time factor ([`super::realtime`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use sph_sim::bench::{BenchRow, bench_step_at};
use sph_sim::{ControllerSpec, write_atomic};

use super::plot;
use super::sim::{check_output, parse_controllers, pool};

/// `bench`: one controller step against swarm size at fixed density (paper Fig. 6).
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Controllers (comma-separated; default sph-obs).
    #[arg(long, value_delimiter = ',', default_value = "sph-obs")]
    pub controller: Vec<String>,
    /// Swarm sizes (up to 10⁶ robots: about 0.5 GB and a few seconds a size at 20 neighbours).
    #[arg(long, value_delimiter = ',', default_value = "10,30,100,300,1000,3000,10000,100000,1000000")]
    pub robots: Vec<usize>,
    /// Threads of the pool the step runs in (the SPH step spreads over them).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Density: the mean number of robots inside the kernel support, or `rest` for the SPH
    /// rest spacing of 0.06 m (about 218).
    #[arg(long, default_value = "20", value_parser = parse_neighbours)]
    pub neighbours: Neighbours,
    /// Write rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw time against N (log axes) to this `.svg` or `.png`.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Instead of the controller step: the simulator's real-time factor, one trial of each
    /// of these fields (built-in names or `.toml` paths, comma-separated) per controller
    /// (docs/scale.md §5). `--robots`, `--neighbours` and `--plot` do not apply.
    #[arg(long, value_delimiter = ',')]
    pub sim: Vec<String>,
    /// With `--sim`: simulated seconds per trial (less if the trial ends first).
    #[arg(long, default_value_t = 10.0, requires = "sim")]
    pub sim_time: f64,
    /// With `--sim`: the trial seed.
    #[arg(long, default_value_t = 0, requires = "sim")]
    pub seed: u64,
}

/// The density of `bench --neighbours`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighbours {
    /// A mean count inside the kernel support.
    Count(f64),
    /// The SPH rest spacing ([`sph_sim::bench::PITCH`]).
    Rest,
}

fn parse_neighbours(s: &str) -> Result<Neighbours, String> {
    if s == "rest" {
        return Ok(Neighbours::Rest);
    }
    match s.parse::<f64>() {
        Ok(k) if k.is_finite() && k > 0.0 => Ok(Neighbours::Count(k)),
        _ => Err(format!("expected a positive number of neighbours or `rest`, got `{s}`")),
    }
}

/// `bench`: the Fig. 6 step-time study.
pub fn run_bench(args: &BenchArgs) -> Result<()> {
    check_output("--json", args.json.as_deref(), &[])?;
    check_output("--plot", args.plot.as_deref(), &["svg", "png"])?;
    if let Some(&n) = args.robots.iter().find(|&&n| n > sph_sim::limits::MAX_ROBOTS) {
        bail!(
            "--robots {n}: expected at most {} robots (the memory limit sph_sim::limits::MAX_ROBOTS, docs/reliability.md)",
            sph_sim::limits::MAX_ROBOTS
        );
    }
    let kinds = parse_controllers(&args.controller)?;
    let pool = pool(Some(args.threads))?;
    if !args.sim.is_empty() {
        return super::realtime::run(args, &kinds, &pool);
    }
    let pitch = match args.neighbours {
        Neighbours::Rest => sph_sim::bench::PITCH,
        Neighbours::Count(k) => sph_sim::bench::pitch_for_neighbours(k)
            .with_context(|| format!("--neighbours {k}: expected a positive number"))?,
    };
    let neighbours = sph_sim::bench::neighbours_at(pitch);
    let mut rows = Vec::new();
    // The SPH step runs on the widest instruction-set level this CPU has (same numbers on
    // every level); the figures depend on it, so it is printed and recorded.
    let isa = sph_core::isa::Isa::detect().name();
    println!(
        "SPH step instruction set: {isa}; pitch {pitch:.4} m ({neighbours:.1} neighbours in the support)"
    );
    println!(
        "{:<15}{:>9}{:>9}{:>16}{:>16}",
        "controller", "robots", "threads", "median step", "peak B/robot"
    );
    for k in kinds {
        let params = sph_core::registry::ControllerParams::defaults_for(k);
        let spec = ControllerSpec { kind: k, params };
        for &n in &args.robots {
            if n == 0 {
                bail!("--robots: sizes must be at least 1");
            }
            // A first timing decides how many repeats fit in about 0.5 s (5..=50; at most 5.5 s
            // of simulated motion, so the swarm's density stays put).
            // The peak covers the probe too: measured from before it, no memory the probe
            // freed (and the allocator kept) hides the timed run's.
            let before = peak_memory::reset();
            let probe = pool.install(|| bench_step_at(&spec, n, pitch, 2, 3))?;
            let repeats = ((0.5 / probe.max(1e-7)) as usize).clamp(5, 50);
            let median = pool.install(|| bench_step_at(&spec, n, pitch, 5, repeats))?;
            let per_robot =
                before.and_then(|b| peak_memory::peak().map(|p| p.saturating_sub(b) as f64 / n as f64));
            let mem = per_robot.map_or_else(|| "-".to_owned(), |b| format!("{b:.0}"));
            println!("{:<15}{n:>9}{:>9}{:>13.3} ms{mem:>16}", k.name(), args.threads, median * 1e3);
            rows.push(BenchRow {
                controller: k.name().to_owned(),
                robots: n,
                threads: args.threads,
                neighbours: Some(neighbours),
                peak_bytes_per_robot: per_robot,
                median_step_s: median,
                repeats,
            });
        }
    }
    println!("paper (Fig. 6): about 50 ms per step at 100 robots, single-threaded C#");
    if let Some(p) = &args.json {
        let doc = serde_json::json!({
            "version": sph_sim::VERSION,
            "config": {"density_pitch_m": pitch, "neighbours": neighbours, "threads": args.threads, "isa": isa},
            "rows": rows,
        });
        write_atomic(p, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    if let Some(p) = &args.plot {
        plot::write_scaling(p, &rows)?;
    }
    Ok(())
}

/// Peak resident memory of this process (Linux `/proc/self`; `None` elsewhere).
mod peak_memory {
    /// A `kB` field of `/proc/self/status`, in bytes.
    fn status_bytes(key: &str) -> Option<u64> {
        let s = std::fs::read_to_string("/proc/self/status").ok()?;
        let line = s.lines().find(|l| l.starts_with(key))?;
        let kb: u64 = line[key.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kb * 1024)
    }

    /// Reset the peak (`VmHWM`) to the current resident size and return that size, bytes.
    pub fn reset() -> Option<u64> {
        // Writing 5 to clear_refs resets VmHWM (Linux ≥ 4.0).
        std::fs::write("/proc/self/clear_refs", "5").ok()?;
        status_bytes("VmRSS:")
    }

    /// The peak resident size since the last [`reset`], bytes.
    pub fn peak() -> Option<u64> {
        status_bytes("VmHWM:")
    }
}
