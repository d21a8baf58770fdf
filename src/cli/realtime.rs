//! `bench --sim FIELD`: the simulator's real-time factor, one trial of each field per
//! controller, in a pool of `--threads` threads (sph_sim::realtime; docs/scale.md §5).

use anyhow::{Context, Result, bail};
use sph_core::registry::ControllerKind;
use sph_sim::{ControllerSpec, Scenario, write_atomic};

use super::bench::BenchArgs;

/// Run `--sim`: print a row per field and controller, and write them to `--json`.
pub fn run(args: &BenchArgs, kinds: &[ControllerKind], pool: &rayon::ThreadPool) -> Result<()> {
    if !(args.sim_time.is_finite() && args.sim_time > 0.0) {
        bail!("--sim-time {}: expected a positive number of simulated seconds", args.sim_time);
    }
    println!(
        "{:<22}{:<10}{:>8}{:>8}{:>10}{:>10}{:>10}{:>11}  outcome",
        "field", "controller", "robots", "threads", "sim s", "setup s", "wall s", "× real"
    );
    let mut rows = Vec::new();
    for field in &args.sim {
        let s = Scenario::load(field).with_context(|| format!("--sim {field}"))?;
        let profile = s.robots.profile.profile();
        for &kind in kinds {
            let spec = ControllerSpec::for_scenario(kind, &s, field)?.for_profile(&s, &profile)?;
            let r = pool.install(|| {
                sph_sim::realtime::measure(&s, &spec, profile, args.seed, args.sim_time, args.threads)
            })?;
            println!(
                "{:<22}{:<10}{:>8}{:>8}{:>10.1}{:>10.2}{:>10.2}{:>10.2}×  {} ({:.1} % in the goal)",
                s.name,
                r.controller,
                r.robots,
                r.threads,
                r.sim_time_s,
                r.setup_s,
                r.wall_s,
                r.realtime_factor,
                r.outcome,
                100.0 * r.goal_fraction_final
            );
            rows.push(serde_json::json!({"field": s.name, "report": r}));
        }
    }
    if let Some(p) = &args.json {
        let doc = serde_json::json!({
            "version": sph_sim::VERSION,
            "config": {"threads": args.threads, "sim_time_s": args.sim_time, "seed": args.seed},
            "rows": rows,
        });
        write_atomic(p, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    Ok(())
}
