//! A replay page of the largest size the page is meant for, for timing it in a browser
//! (docs/replay.md, "Smoothness"): `robots` robots over `seconds` s at 0.1 s cycles, fed to
//! the [`Recorder`] cycle by cycle (so the decimation rule runs as in a real trial), with
//! synthetic motion (each robot drifts from its lattice place towards the goal with a
//! per-robot wobble) and a point inferred every 10 cycles on the field's disc obstacle.
//!
//! ```sh
//! cargo run --release -p sph-sim --example replay_heavy -- 1000 1000 big.html
//! ```

use sph_core::math::{Real, Vector};
use sph_sim::replay::{DEFAULT_FRAME_BUDGET, PageInfo, Recorder, page};
use sph_sim::{Scenario, TrialRecord};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let robots: usize = args.get(1).map_or(Ok(1000), |s| s.parse())?;
    let seconds: f64 = args.get(2).map_or(Ok(1000.0), |s| s.parse())?;
    let out = args.get(3).map_or("replay_heavy.html", String::as_str);
    let side = (robots as f64).sqrt().ceil() as usize;
    let w = (side as f64 * 0.08 * 2.5).max(1.0);
    let field = Scenario::from_toml_str(
        &format!(
            "name = \"heavy\"\ntime_limit = {seconds}\n[field]\nwidth = {w}\nheight = {w}\n\
             [start]\nmin = [0.02, 0.02]\nmax = [{s}, {s}]\n[goal]\npoint = [{g}, {g}]\nradius = {r}\n\
             speed_threshold = 0.1\n[robots]\ncount = {robots}\n\
             [[obstacles]]\ntype = \"circle\"\ncentre = [{c}, {c}]\nradius = {cr}\n",
            s = side as f64 * 0.08 + 0.04,
            g = w * 0.8,
            r = w * 0.15,
            c = w * 0.55,
            cr = w * 0.08,
        ),
        "replay_heavy",
    )?;
    let cycles = (seconds / 0.1).round() as u64;
    let mut rec = Recorder::new(robots, 0.1, DEFAULT_FRAME_BUDGET);
    let goal = Vector::new(field.goal.point[0], field.goal.point[1]);
    let start: Vec<Vector> = (0..robots)
        .map(|i| Vector::new(0.04 + 0.08 * (i % side) as Real, 0.04 + 0.08 * (i / side) as Real))
        .collect();
    let centre = Vector::new(w as Real * 0.55, w as Real * 0.55);
    let mut points: Vec<Vector> = Vec::new();
    for c in 0..=cycles {
        let f = (c as Real / cycles.max(1) as Real).min(1.0);
        let poses = start.iter().enumerate().map(|(i, s)| {
            let wob = (c as Real * 0.05 + i as Real).sin() * 0.01;
            let p = s + (goal - s) * f + Vector::new(wob, -wob);
            let d = goal - s;
            [p.x, p.y, d.y.atan2(d.x) + wob * 10.0]
        });
        if c % 10 == 0 && points.len() < 2000 {
            let a = points.len() as Real * 0.37;
            points.push(centre + Vector::new(a.cos(), a.sin()) * (w as Real * 0.08));
        }
        rec.push(c, poses, &points);
    }
    let recording = rec.finish();
    let record = TrialRecord { sim_time_s: seconds, valid: true, ..TrialRecord::default() };
    let html = page(
        &field,
        &record,
        &recording,
        &PageInfo { title: "heavy (synthetic motion)", ..Default::default() },
    );
    std::fs::write(out, &html)?;
    println!(
        "{out}: {robots} robots, {cycles} cycles, stride {}, {} frames, {} points, {:.1} MB",
        recording.stride,
        recording.cycles.len(),
        recording.points.len(),
        html.len() as f64 / 1e6
    );
    Ok(())
}
