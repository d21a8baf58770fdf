//! Plots as hand-written SVG, and PNG through resvg (feature `png`).
//!
//! - [`trajectories_svg`]: the paper's Fig. 4: obstacles black, start area and goal lime
//!   green, each robot's trajectory blue, final positions red, inferred collision points
//!   magenta.
//! - [`scaling_svg`]: the paper's Fig. 6: controller step time against the number of
//!   robots on log–log axes, with the paper's 50 ms at 100 robots marked.

use std::fmt::Write as _;

use sph_core::math::Real;

use crate::error::SimError;
use crate::scenario::{ROBOT_RADIUS, Scenario};
use crate::trial::TrialRecord;

const LIME: &str = "#32cd32";
const BLUE: &str = "#1f4fd8";
const RED: &str = "#e02020";
const MAGENTA: &str = "#ff00ff";

/// The line colours of the project's charts, one per series in order (matplotlib's
/// "tab10" order).
pub(crate) const SERIES_COLOURS: [&str; 7] =
    ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"];

/// The margins (left, right, top, bottom, px) and size (width, height, px) of a chart.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    pub l: f64,
    pub r: f64,
    pub t: f64,
    pub b: f64,
    pub pw: f64,
    pub ph: f64,
}

impl Frame {
    /// The plot box and the two axis labels (x below the box, y rotated on the left).
    pub(crate) fn axes(&self, o: &mut String, font: &str, x_label: &str, y_label: &str) {
        let Frame { l, r, t, b, pw, ph } = *self;
        let _ = writeln!(
            o,
            r#"<rect x="{l}" y="{t}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            pw - l - r,
            ph - t - b
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{}" {font} font-size="13" text-anchor="middle">{x_label}</text>"#,
            (l + pw - r) / 2.0,
            ph - 15.0
        );
        let _ = writeln!(
            o,
            r#"<text x="20" y="{0}" {font} font-size="13" text-anchor="middle" transform="rotate(-90 20 {0})">{y_label}</text>"#,
            (t + ph - b) / 2.0
        );
    }
}

/// Fig. 4 for one trial: the scenario and `record`'s trajectories (the record must have been
/// run with `record_trajectory`; without it only final positions and points are drawn).
/// `title` goes above the field. `size_px` is the longer side of the field in pixels.
pub fn trajectories_svg(scenario: &Scenario, record: &TrialRecord, title: &str, size_px: f64) -> String {
    let (w, h) = (scenario.field.width as f64, scenario.field.height as f64);
    let s = size_px / w.max(h);
    let margin = 20.0;
    let top = 30.0;
    let (pw, ph) = (w * s + 2.0 * margin, h * s + margin + top);
    let x = |v: Real| margin + v as f64 * s;
    let y = |v: Real| top + (h - v as f64) * s;
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.0}" height="{ph:.0}" viewBox="0 0 {pw:.1} {ph:.1}">"#
    );
    let _ = writeln!(o, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        o,
        r#"<text x="{margin}" y="20" font-family="DejaVu Sans, sans-serif" font-size="14">{}</text>"#,
        escape(title)
    );
    // Start area and goal.
    let st = &scenario.start;
    let _ = writeln!(
        o,
        r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{LIME}" fill-opacity="0.35" stroke="{LIME}" stroke-width="2"/>"#,
        x(st.min[0]),
        y(st.max[1]),
        (st.max[0] - st.min[0]) as f64 * s,
        (st.max[1] - st.min[1]) as f64 * s
    );
    let g = scenario.goal.point;
    // A formation's goal is its shape (drawn by `plot_formation`), not the goal disc.
    if scenario.formation.is_none() {
        let _ = writeln!(
            o,
            r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="none" stroke="{LIME}" stroke-width="1.5" stroke-dasharray="6 4"/>"#,
            x(g[0]),
            y(g[1]),
            scenario.goal.radius as f64 * s
        );
        let _ = writeln!(o, r#"<circle cx="{:.2}" cy="{:.2}" r="6" fill="{LIME}"/>"#, x(g[0]), y(g[1]));
    }
    // Obstacles.
    for ob in &scenario.obstacles {
        for poly in ob.outlines(64) {
            let pts: Vec<String> = poly.iter().map(|p| format!("{:.2},{:.2}", x(p[0]), y(p[1]))).collect();
            let _ = writeln!(o, r#"<polygon points="{}" fill="black"/>"#, pts.join(" "));
        }
    }
    // Walls.
    let _ = writeln!(
        o,
        r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="black" stroke-width="3"/>"#,
        x(0.0),
        y(h as Real),
        w * s,
        h * s
    );
    // Trajectories.
    if let Some(t) = &record.trajectory {
        let n = t.first().map_or(0, |c| c.len());
        for i in 0..n {
            let pts: Vec<String> =
                t.iter().filter_map(|c| c.get(i)).map(|p| format!("{:.2},{:.2}", x(p[0]), y(p[1]))).collect();
            let _ = writeln!(
                o,
                r#"<polyline points="{}" fill="none" stroke="{BLUE}" stroke-width="1.2" stroke-opacity="0.8"/>"#,
                pts.join(" ")
            );
        }
    }
    for p in &record.final_positions {
        let _ = writeln!(
            o,
            r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="{RED}" fill-opacity="0.8"/>"#,
            x(p[0]),
            y(p[1]),
            ROBOT_RADIUS as f64 * s
        );
    }
    for p in &record.collision_points {
        let _ = writeln!(o, r#"<circle cx="{:.2}" cy="{:.2}" r="3.5" fill="{MAGENTA}"/>"#, x(p[0]), y(p[1]));
    }
    o.push_str("</svg>\n");
    o
}

/// One series of [`scaling_svg`]: a label and `(robots, seconds per step)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points `(N, seconds)`.
    pub points: Vec<(f64, f64)>,
}

/// Fig. 6: step time against the number of robots, log–log, with the paper's 50 ms at 100
/// robots marked.
pub fn scaling_svg(series: &[Series], title: &str) -> String {
    let (pw, ph) = (720.0, 480.0);
    let (l, r, t, b) = (80.0, 200.0, 40.0, 60.0);
    let mut xs: Vec<f64> =
        series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).filter(|v| *v > 0.0).collect();
    let mut ys: Vec<f64> =
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).filter(|v| *v > 0.0).collect();
    xs.push(100.0);
    ys.push(0.05);
    let dec = |v: &[f64], f: fn(f64, f64) -> f64, init: f64| v.iter().copied().fold(init, f).log10();
    let (x0, x1) = (
        dec(&xs, f64::min, f64::INFINITY).floor(),
        dec(&xs, f64::max, 0.0).ceil().max(dec(&xs, f64::min, f64::INFINITY).floor() + 1.0),
    );
    let (y0, y1) = (
        dec(&ys, f64::min, f64::INFINITY).floor(),
        dec(&ys, f64::max, 0.0).ceil().max(dec(&ys, f64::min, f64::INFINITY).floor() + 1.0),
    );
    let px = |v: f64| l + (v.log10() - x0) / (x1 - x0) * (pw - l - r);
    let py = |v: f64| ph - b - (v.log10() - y0) / (y1 - y0) * (ph - t - b);
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{pw}" height="{ph}" viewBox="0 0 {pw} {ph}">"#
    );
    let _ = writeln!(o, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let font = r#"font-family="DejaVu Sans, sans-serif""#;
    let _ = writeln!(o, r#"<text x="{l}" y="24" {font} font-size="15">{}</text>"#, escape(title));
    for e in x0 as i32..=x1 as i32 {
        let v = 10f64.powi(e);
        let _ = writeln!(
            o,
            r##"<line x1="{0:.1}" y1="{1}" x2="{0:.1}" y2="{2}" stroke="#ddd"/>"##,
            px(v),
            t,
            ph - b
        );
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{}" {font} font-size="12" text-anchor="middle">{}</text>"#,
            px(v),
            ph - b + 18.0,
            fmt_pow(e)
        );
    }
    for e in y0 as i32..=y1 as i32 {
        let v = 10f64.powi(e);
        let _ = writeln!(
            o,
            r##"<line x1="{l}" y1="{0:.1}" x2="{1}" y2="{0:.1}" stroke="#ddd"/>"##,
            py(v),
            pw - r
        );
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{:.1}" {font} font-size="12" text-anchor="end">{}</text>"#,
            l - 6.0,
            py(v) + 4.0,
            fmt_pow(e)
        );
    }
    Frame { l, r, t, b, pw, ph }.axes(&mut o, font, "robots N", "median step time (s)");
    let colours = SERIES_COLOURS;
    for (k, s) in series.iter().enumerate() {
        let c = colours[k % colours.len()];
        let pts: Vec<String> = s
            .points
            .iter()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1)))
            .collect();
        let _ = writeln!(
            o,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            pts.join(" ")
        );
        for p in s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0) {
            let _ = writeln!(o, r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{c}"/>"#, px(p.0), py(p.1));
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
    // The paper's anchor: 50 ms per step at 100 robots (single-threaded C#, Ryzen 5 PRO 4650U).
    let _ = writeln!(
        o,
        r#"<circle cx="{:.1}" cy="{:.1}" r="6" fill="none" stroke="black" stroke-width="2"/>"#,
        px(100.0),
        py(0.05)
    );
    let _ = writeln!(
        o,
        r#"<text x="{:.1}" y="{:.1}" {font} font-size="12">paper: 50 ms @ 100</text>"#,
        px(100.0) + 9.0,
        py(0.05) - 8.0
    );
    o.push_str("</svg>\n");
    o
}

fn fmt_pow(e: i32) -> String {
    format!("1e{e}")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Rasterise an SVG document to PNG bytes (text uses the system's fonts when found).
///
/// # Errors
/// [`SimError::Plot`] when the SVG cannot be parsed or the image not allocated.
#[cfg(feature = "png")]
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, SimError> {
    use resvg::{tiny_skia, usvg};
    let mut opt = usvg::Options::default();
    opt.fontdb_mut().load_system_fonts();
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| SimError::Plot(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| {
        SimError::Plot(format!("cannot allocate a {}×{} image", size.width(), size.height()))
    })?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| SimError::Plot(e.to_string()))
}

/// Write `svg` to `path` as SVG, or as PNG when the path ends in `.png`, atomically.
///
/// # Errors
/// I/O errors, an unknown extension, or PNG without the `png` feature.
pub fn write_plot(path: &std::path::Path, svg: &str) -> Result<(), SimError> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("svg") => crate::batch::write_atomic(path, svg.as_bytes()),
        #[cfg(feature = "png")]
        Some("png") => crate::batch::write_atomic(path, &svg_to_png(svg)?),
        other => Err(SimError::Plot(format!(
            "{}: expected a .svg{} file, got extension {:?}",
            path.display(),
            if cfg!(feature = "png") { " or .png" } else { "" },
            other
        ))),
    }
}
