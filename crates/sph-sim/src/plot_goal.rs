//! The large-swarm success plot: the fraction of robots in the goal disc against simulated
//! time, one line per field and controller, from the trial records'
//! [`TrialRecord::goal_fraction`] (docs/scale.md §3). SVG, drawn like [`crate::plot`]'s.

use core::fmt::Write as _;

use crate::batch::TableRow;
use crate::plot::{Frame, SERIES_COLOURS};
use crate::trial::{GOAL_FRACTION_EVERY, TrialRecord};

/// One line of [`goal_fraction_svg`].
#[derive(Debug, Clone, PartialEq)]
pub struct GoalSeries {
    /// Legend text.
    pub label: String,
    /// Simulated time of each sample, s.
    pub times_s: Vec<f64>,
    /// Fraction of the robots in the goal disc at each sample (0–1).
    pub fraction: Vec<f64>,
    /// The mean time to 95 % in over the trials that reached it, s.
    pub time_to_95_s: Option<f64>,
}

/// The mean fraction over a row's trials at every sample (a trial that ended early counts
/// with its last sample from then on); `None` when no trial recorded the fraction (fewer
/// than [`crate::trial::GOAL_FRACTION_MIN_ROBOTS`] robots). `period_s` is the control period.
pub fn goal_series(row: &TableRow, period_s: f64) -> Option<GoalSeries> {
    let recs: Vec<&TrialRecord> = row.records.iter().filter(|r| !r.goal_fraction.is_empty()).collect();
    let len = recs.iter().map(|r| r.goal_fraction.len()).max()?;
    let fraction: Vec<f64> = (0..len)
        .map(|k| {
            let sum: f64 =
                recs.iter().map(|r| f64::from(r.goal_fraction[k.min(r.goal_fraction.len() - 1)])).sum();
            sum / recs.len() as f64
        })
        .collect();
    let step = GOAL_FRACTION_EVERY as f64 * period_s;
    let t95: Vec<f64> = recs.iter().filter_map(|r| r.time_to_95_percent_in_goal_s).collect();
    Some(GoalSeries {
        label: format!(
            "{} / {} ({} trials, 95 % in: {}/{})",
            row.scenario,
            row.controller,
            recs.len(),
            t95.len(),
            recs.len()
        ),
        times_s: (0..len).map(|k| k as f64 * step).collect(),
        fraction,
        time_to_95_s: (!t95.is_empty()).then(|| t95.iter().sum::<f64>() / t95.len() as f64),
    })
}

/// Fraction in the goal (0–1) against simulated time (s), linear axes, with the 95 % line and
/// each series' mean time to 95 % marked.
pub fn goal_fraction_svg(series: &[GoalSeries], title: &str) -> String {
    let (pw, ph) = (860.0, 480.0);
    let (l, r, t, b) = (70.0, 340.0, 40.0, 60.0);
    let t_max = series.iter().flat_map(|s| s.times_s.iter().copied()).fold(1.0, f64::max);
    // A round axis end: the next multiple of 10^k, 2·10^k or 5·10^k.
    let mag = 10f64.powf(t_max.log10().floor());
    let x_end = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|e| *e >= t_max).unwrap_or(10.0 * mag);
    let tick = x_end / 10.0;
    let px = |v: f64| l + v / x_end * (pw - l - r);
    let py = |v: f64| ph - b - v * (ph - t - b);
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw}" height="{ph}" viewBox="0 0 {pw} {ph}">"#
    );
    let _ = writeln!(o, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let font = r#"font-family="DejaVu Sans, sans-serif""#;
    let _ = writeln!(o, r#"<text x="{l}" y="24" {font} font-size="15">{}</text>"#, escape(title));
    for k in 0..=10 {
        let v = k as f64 * tick;
        let _ = writeln!(
            o,
            r##"<line x1="{0:.1}" y1="{t}" x2="{0:.1}" y2="{1}" stroke="#ddd"/>"##,
            px(v),
            ph - b
        );
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{}" {font} font-size="12" text-anchor="middle">{}</text>"#,
            px(v),
            ph - b + 18.0,
            v
        );
        let f = k as f64 / 10.0;
        let _ = writeln!(
            o,
            r##"<line x1="{l}" y1="{0:.1}" x2="{1}" y2="{0:.1}" stroke="#ddd"/>"##,
            py(f),
            pw - r
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{:.1}" {font} font-size="12" text-anchor="end">{f:.1}</text>"#,
            l - 6.0,
            py(f) + 4.0
        );
    }
    Frame { l, r, t, b, pw, ph }.axes(&mut o, font, "simulated time (s)", "fraction of robots in the goal");
    let _ = writeln!(
        o,
        r#"<line x1="{l}" y1="{0:.1}" x2="{1}" y2="{0:.1}" stroke="black" stroke-dasharray="4 3"/>"#,
        py(0.95),
        pw - r
    );
    let colours = SERIES_COLOURS;
    for (k, s) in series.iter().enumerate() {
        let c = colours[k % colours.len()];
        let pts: Vec<String> =
            s.times_s.iter().zip(&s.fraction).map(|(x, f)| format!("{:.1},{:.1}", px(*x), py(*f))).collect();
        let _ = writeln!(
            o,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            pts.join(" ")
        );
        if let Some(t95) = s.time_to_95_s {
            let _ = writeln!(o, r#"<circle cx="{:.1}" cy="{:.1}" r="4" fill="{c}"/>"#, px(t95), py(0.95));
        }
        let ly = t + 16.0 + 18.0 * k as f64;
        let _ = writeln!(
            o,
            r#"<line x1="{0}" y1="{ly}" x2="{1}" y2="{ly}" stroke="{c}" stroke-width="2"/>"#,
            pw - r + 10.0,
            pw - r + 30.0
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{}" {font} font-size="12">{}</text>"#,
            pw - r + 35.0,
            ly + 4.0,
            escape(&s.label)
        );
    }
    o.push_str("</svg>\n");
    o
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(fraction: &[f32], t95: Option<f64>) -> TrialRecord {
        TrialRecord {
            goal_fraction: fraction.to_vec(),
            time_to_95_percent_in_goal_s: t95,
            ..TrialRecord::default()
        }
    }

    /// The mean over trials pads a short trial with its last sample, and the plot draws one
    /// line per series with the 95 % marker of those that reached it.
    #[test]
    fn series_average_trials_and_the_plot_draws_them() {
        let row = TableRow::summarise(
            "f",
            "sph-obs",
            "ideal",
            vec![record(&[0.0, 0.5, 1.0], Some(2.0)), record(&[0.0, 0.25], None), record(&[], None)],
        );
        let s = goal_series(&row, 0.1).unwrap();
        assert_eq!(s.times_s, vec![0.0, 1.0, 2.0]);
        assert_eq!(s.fraction, vec![0.0, 0.375, 0.625]);
        assert_eq!(s.time_to_95_s, Some(2.0));
        assert!(s.label.contains("2 trials") && s.label.contains("1/2"), "{}", s.label);
        let none = TableRow::summarise("f", "rvo", "ideal", vec![record(&[], None)]);
        assert_eq!(goal_series(&none, 0.1), None);
        let svg =
            goal_fraction_svg(&[s.clone(), GoalSeries { label: "b<".into(), time_to_95_s: None, ..s }], "t");
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert_eq!(svg.matches(r#"r="4""#).count(), 1);
        assert!(svg.contains("b&lt;") && svg.ends_with("</svg>\n"));
    }
}
