//! The Fig. 4-style plot of a formation trial: [`trajectories_svg`] (obstacles, start area,
//! trajectories, final positions, inferred points) with the targets drawn (reachable: green
//! rings of the tolerance's radius; unreachable: grey crosses), the targets the blocked-target
//! rule moved (a dashed grey line from the shape's place to a grey square) and the evaluator's
//! matched pairs (a line from each reachable target to its robot's final position).

use std::fmt::Write as _;

use sph_core::math::Real;

use crate::convert::na_from_array;
use crate::error::SimError;
use crate::formation::{FormationTargets, assign::match_targets};
use crate::plot::trajectories_svg;
use crate::scenario::Scenario;
use crate::trial::TrialRecord;

const GREEN: &str = "#138a36";
const GREY: &str = "#888888";
const ORANGE: &str = "#f28e00";

/// The formation plot of `record` in `scenario` (which must have a `[formation]`); `size_px`
/// as in [`trajectories_svg`].
///
/// # Errors
/// [`SimError::Scenario`] when the scenario has no formation or its shape cannot be sampled.
pub fn formation_svg(
    scenario: &Scenario,
    record: &TrialRecord,
    title: &str,
    size_px: f64,
) -> Result<String, SimError> {
    let f = scenario
        .formation
        .as_ref()
        .ok_or_else(|| SimError::scenario(&scenario.name, "formation", "expected a [formation] table"))?;
    let targets = FormationTargets::new(scenario, f, &scenario.name)?;
    let mut svg = trajectories_svg(scenario, record, title, size_px);
    // The same frame as trajectories_svg.
    let (w, h) = (scenario.field.width as f64, scenario.field.height as f64);
    let s = size_px / w.max(h);
    let (margin, top) = (20.0, 30.0);
    let x = |v: Real| margin + v as f64 * s;
    let y = |v: Real| top + (h - v as f64) * s;
    let mut o = String::new();
    let reachable: Vec<[Real; 2]> =
        targets.targets.iter().zip(&targets.reachable).filter(|(_, r)| **r).map(|(t, _)| *t).collect();
    let robots: Vec<_> = record.final_positions.iter().map(|p| na_from_array(*p)).collect();
    if reachable.len() <= robots.len() {
        let t: Vec<_> = reachable.iter().map(|p| na_from_array(*p)).collect();
        for (j, &i) in match_targets(&t, &robots)?.iter().enumerate() {
            let (a, b) = (reachable[j], record.final_positions[i]);
            let _ = writeln!(
                o,
                r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{ORANGE}" stroke-width="1.2"/>"#,
                x(a[0]),
                y(a[1]),
                x(b[0]),
                y(b[1])
            );
        }
    }
    for (t, r) in targets.targets.iter().zip(&targets.reachable) {
        if *r {
            let _ = writeln!(
                o,
                r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="none" stroke="{GREEN}" stroke-width="1.5"/>"#,
                x(t[0]),
                y(t[1]),
                (f.tolerance as f64 * s).max(2.0)
            );
        } else {
            let (cx, cy, d) = (x(t[0]), y(t[1]), 4.0);
            let _ = writeln!(
                o,
                r#"<path d="M{:.2},{:.2}L{:.2},{:.2}M{:.2},{:.2}L{:.2},{:.2}" stroke="{GREY}" stroke-width="1.5"/>"#,
                cx - d,
                cy - d,
                cx + d,
                cy + d,
                cx - d,
                cy + d,
                cx + d,
                cy - d
            );
        }
    }
    if let Some(fr) = &record.formation {
        for m in &fr.relocated_targets {
            let (cx, cy, d) = (x(m.to[0]), y(m.to[1]), 4.0);
            let _ = writeln!(
                o,
                r#"<line x1="{:.2}" y1="{:.2}" x2="{cx:.2}" y2="{cy:.2}" stroke="{GREY}" stroke-width="1" stroke-dasharray="3,2"/>"#,
                x(m.from[0]),
                y(m.from[1]),
            );
            let _ = writeln!(
                o,
                r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="{GREY}" stroke-width="1.5"/>"#,
                cx - d,
                cy - d,
                2.0 * d,
                2.0 * d
            );
        }
    }
    let end = svg.rfind("</svg>").unwrap_or(svg.len());
    svg.insert_str(end, &o);
    Ok(svg)
}

/// Write [`formation_svg`] to `path` (`.svg`, or `.png` with the `png` feature).
///
/// # Errors
/// As [`formation_svg`], or writing the file.
pub fn write_formation(
    path: &std::path::Path,
    scenario: &Scenario,
    record: &TrialRecord,
    title: &str,
) -> Result<(), SimError> {
    let svg = formation_svg(scenario, record, title, 720.0)?;
    crate::plot::write_plot(path, &svg)
}
