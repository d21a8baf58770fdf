//! The suite's plot: reachability by family with 95 % Wilson intervals as error bars, one
//! series (colour) per controller, as hand-written SVG in the style of [`crate::plot`]
//! (PNG through [`crate::plot::write_plot`]).

use std::fmt::Write as _;

use crate::plot::{Frame, SERIES_COLOURS};
use crate::suite::SuiteSummary;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Reachability (success rate) per family of `summary.by_family`, a dot per controller with
/// its Wilson interval as an error bar; families along x in name order, controllers side by
/// side within a family, in the order they first appear.
pub fn reachability_svg(summary: &SuiteSummary, title: &str) -> String {
    let mut families: Vec<&str> = Vec::new();
    let mut controllers: Vec<&str> = Vec::new();
    for g in &summary.by_family {
        let f = g.family.as_deref().unwrap_or("");
        if !families.contains(&f) {
            families.push(f);
        }
        if !controllers.contains(&g.controller.as_str()) {
            controllers.push(&g.controller);
        }
    }
    let slot = 90.0_f64.max(24.0 * controllers.len() as f64);
    let (l, r, t, b) = (70.0, 170.0, 40.0, 70.0);
    let pw = l + r + slot * families.len().max(1) as f64;
    let ph = 420.0;
    let py = |v: f64| ph - b - v.clamp(0.0, 1.0) * (ph - t - b);
    let font = r#"font-family="DejaVu Sans, sans-serif""#;
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.1} {ph:.1}">"#
    );
    let _ = writeln!(o, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(o, r#"<text x="{l}" y="24" {font} font-size="15">{}</text>"#, escape(title));
    for k in 0..=5 {
        let v = k as f64 / 5.0;
        let _ = writeln!(
            o,
            r##"<line x1="{l}" y1="{0:.1}" x2="{1:.1}" y2="{0:.1}" stroke="#ddd"/>"##,
            py(v),
            pw - r
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{:.1}" {font} font-size="12" text-anchor="end">{v:.1}</text>"#,
            l - 6.0,
            py(v) + 4.0
        );
    }
    Frame { l, r, t, b, pw, ph }.axes(&mut o, font, "family", "reachability (95 % Wilson interval)");
    let nc = controllers.len().max(1) as f64;
    for (i, f) in families.iter().enumerate() {
        let x0 = l + slot * i as f64;
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{}" {font} font-size="12" text-anchor="middle">{}</text>"#,
            x0 + slot / 2.0,
            ph - b + 18.0,
            escape(f)
        );
        for g in summary.by_family.iter().filter(|g| g.family.as_deref() == Some(f)) {
            let k = controllers.iter().position(|c| *c == g.controller).unwrap_or(0);
            let c = SERIES_COLOURS[k % SERIES_COLOURS.len()];
            let x = x0 + slot * (k as f64 + 0.5) / nc;
            let (y, lo, hi) = (py(g.success_rate), py(g.ci_low), py(g.ci_high));
            let _ = writeln!(
                o,
                r#"<line x1="{x:.1}" y1="{lo:.1}" x2="{x:.1}" y2="{hi:.1}" stroke="{c}" stroke-width="1.5"/>"#
            );
            for yy in [lo, hi] {
                let _ = writeln!(
                    o,
                    r#"<line x1="{:.1}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="{c}" stroke-width="1.5"/>"#,
                    x - 5.0,
                    x + 5.0
                );
            }
            let _ = writeln!(
                o,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="{c}"><title>{} / {}: {}/{}</title></circle>"#,
                escape(f),
                escape(&g.controller),
                g.successes,
                g.trials
            );
        }
    }
    for (k, name) in controllers.iter().enumerate() {
        let c = SERIES_COLOURS[k % SERIES_COLOURS.len()];
        let ly = t + 16.0 + 18.0 * k as f64;
        let _ = writeln!(o, r#"<circle cx="{:.1}" cy="{ly}" r="4" fill="{c}"/>"#, pw - r + 20.0);
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{}" {font} font-size="12">{}</text>"#,
            pw - r + 32.0,
            ly + 4.0,
            escape(name)
        );
    }
    o.push_str("</svg>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::suite::GroupStats;

    fn g(family: &str, controller: &str, s: usize, n: usize) -> GroupStats {
        let (ci_low, ci_high) = crate::suite::wilson_interval(s, n, crate::suite::Z_95);
        GroupStats {
            family: Some(family.into()),
            robots: None,
            controller: controller.into(),
            fields: 1,
            trials: n,
            valid_trials: n,
            successes: s,
            success_rate: s as f64 / n as f64,
            ci_low,
            ci_high,
            mean_time_s: None,
            median_time_s: None,
            time_ratio: None,
            failures: Default::default(),
        }
    }

    #[test]
    fn one_dot_and_bar_per_family_and_controller() {
        let summary = SuiteSummary {
            by_family: vec![g("a", "sph-obs", 4, 5), g("a", "rvo", 1, 5), g("b&c", "sph-obs", 5, 5)],
            by_count: vec![],
            overall: vec![],
        };
        let svg = reachability_svg(&summary, "suite");
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        // 3 points + 2 legend dots; 3 bars with 2 caps each, plus 6 grid lines.
        assert_eq!(svg.matches("<circle").count(), 5);
        assert_eq!(svg.matches("<line").count(), 9 + 6);
        assert!(svg.contains("b&amp;c") && svg.contains(">rvo<"));
        #[cfg(feature = "png")]
        assert!(crate::plot::svg_to_png(&svg).unwrap().starts_with(b"\x89PNG"));
    }
}
