//! The formation parts of `table` and `run`: the `--set formation` choice and the table of
//! formation metrics printed under the success table (docs/formation.md).

use std::fmt::Write as _;

use anyhow::{Result, bail};
use sph_sim::formation::FormationTargets;
use sph_sim::{Scenario, TableRow};

/// Whether `--set` names the formation set (`None`: no set given).
///
/// # Errors
/// An unknown set name.
pub fn is_formation_set(set: Option<&str>) -> Result<bool> {
    match set {
        None => Ok(false),
        Some("formation") => Ok(true),
        Some(other) => bail!("--set {other}: expected `formation` (the built-in formation fields)"),
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.digits$}"))
}

/// The formation metrics of the formation rows among `rows`, one line each (empty when
/// there are none).
pub fn format_formation(rows: &[TableRow]) -> String {
    let mut o = String::new();
    if rows.iter().all(|r| r.formation.is_none()) {
        return o;
    }
    let _ = writeln!(
        o,
        "\nformation: field / controller: successes, T_success (mean over successes), occupancy, T90, matched error, Hausdorff, stuck robots, unreachable targets (means over trials)"
    );
    let _ = writeln!(
        o,
        "{:<22} {:<14} {:>7} {:>9} {:>9} {:>7} {:>9} {:>9} {:>6} {:>5}",
        "field",
        "controller",
        "succ",
        "T_succ s",
        "occupancy",
        "T90 s",
        "error m",
        "Hausd. m",
        "stuck",
        "unre."
    );
    for r in rows {
        let Some(f) = &r.formation else { continue };
        let _ = writeln!(
            o,
            "{:<22} {:<14} {:>7} {:>9} {:>9.3} {:>7} {:>9.4} {:>9.4} {:>6.1} {:>5}",
            r.scenario,
            r.controller,
            format!("{}/{}", r.successes, r.trials),
            opt(r.mean_time_s, 1),
            f.mean_occupancy,
            opt(f.mean_t90_s, 1),
            f.mean_matched_error_m,
            f.mean_hausdorff_m,
            f.mean_stuck_robots,
            f.unreachable_targets
        );
    }
    o
}

/// `, N formation targets (K unreachable)` for a formation scenario, else empty: what
/// `scenarios --check` adds to its line.
pub fn targets_note(s: &Scenario) -> String {
    let Some(f) = &s.formation else { return String::new() };
    match FormationTargets::new(s, f, &s.name) {
        Ok(t) => format!(", {} formation targets ({} unreachable)", t.targets.len(), t.unreachable()),
        Err(e) => format!(", formation targets: {e}"),
    }
}
