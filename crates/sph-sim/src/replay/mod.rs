//! The replay page: one self-contained HTML file (no network) that plays a trial back.
//!
//! - [`Recorder`] watches a [`Trial`] cycle by cycle: every robot's true pose on a decimated
//!   set of cycles, and every collision point the swarm inferred with the cycle it appeared
//!   (and, if the controller dropped it, the cycle it vanished), kept exactly every cycle.
//! - [`page`] turns a [`Recording`], its scenario and its [`TrialRecord`] into the HTML text:
//!   the template `page.html` (canvas drawing, controls, side panel; plain JavaScript) with the
//!   data embedded as JSON.
//! - [`record_trial`] runs a trial start to end with a recorder.
//!
//! Decimation rule: the recorder keeps the cycles that are multiples of a stride `k`, a power
//! of two, the smallest for which kept frames × robots ≤ the budget
//! ([`DEFAULT_FRAME_BUDGET`] robot-frames), plus the last cycle. It starts at `k = 1` and
//! doubles `k` (dropping every other kept frame) whenever the budget is exceeded, so memory
//! stays bounded for a trial of any length. The page's step buttons move one kept frame
//! (`k` cycles). docs/replay.md gives the figures.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use serde::Serialize;
use sph_core::controller::Controller;
use sph_core::math::{Real, Vector};

use crate::error::SimError;
use crate::scenario::{ROBOT_RADIUS, Scenario};
use crate::trial::{Trial, TrialOptions, TrialRecord};

/// Robot-frames (robots × kept frames) a recording keeps at most by default: 1,000 robots
/// over 400 frames, a page of about 6 MB that a browser parses in well under a second.
pub const DEFAULT_FRAME_BUDGET: usize = 400_000;

/// The page template; `/*REPLAY_DATA*/null` is replaced by the recording's JSON.
const TEMPLATE: &str = include_str!("page.html");
const DATA_MARK: &str = "/*REPLAY_DATA*/null";

/// One inferred collision point and its lifetime, in control cycles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayPoint {
    /// Position, m.
    pub point: [Real; 2],
    /// The first cycle at whose end the controller held the point.
    pub born: u64,
    /// The first cycle at whose end it no longer did (`None`: held to the end).
    pub gone: Option<u64>,
}

/// What a replay page shows of one trial: decimated poses and inferred points with their
/// birth cycles. Built by a [`Recorder`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// Robots.
    pub robots: usize,
    /// The control period, s.
    pub period_s: f64,
    /// The decimation stride, cycles between kept frames (a power of two).
    pub stride: u64,
    /// The cycle of each kept frame, increasing (the last is the trial's last cycle).
    pub cycles: Vec<u64>,
    /// Per kept frame, `[x, y, heading]` per robot (m, m, rad), true poses.
    pub frames: Vec<Vec<[f32; 3]>>,
    /// Every point the controller inferred during the trial.
    pub points: Vec<ReplayPoint>,
}

/// Watches a trial cycle by cycle and keeps what its replay page needs (module docs: the
/// decimation rule).
#[derive(Debug, Clone)]
pub struct Recorder {
    budget: usize,
    rec: Recording,
    /// The pose of the last observed cycle, kept when that cycle is not on the stride.
    last: Option<(u64, Vec<[f32; 3]>)>,
    /// Index into `rec.points` of every point currently held, by its coordinates' bits.
    alive: HashMap<(u32, u32), usize>,
    seen: Vec<(u32, u32)>,
    seen_set: HashSet<(u32, u32)>,
}

impl Recorder {
    /// A recorder for `robots` robots keeping at most `budget` robot-frames (at least two
    /// frames are kept whatever the budget: the first and the last).
    pub fn new(robots: usize, period_s: f64, budget: usize) -> Recorder {
        Recorder {
            budget: budget.max(2 * robots.max(1)),
            rec: Recording { robots, period_s, stride: 1, ..Recording::default() },
            last: None,
            alive: HashMap::new(),
            seen: Vec::new(),
            seen_set: HashSet::new(),
        }
    }

    /// Observe `trial` as it stands (call after [`Trial::new`] and after every
    /// [`Trial::step`]); a cycle already observed is ignored.
    pub fn observe<C: Controller>(&mut self, trial: &Trial<C>) {
        let poses = trial.positions().iter().zip(trial.headings()).map(|(p, &h)| [p.x, p.y, h]);
        self.push(trial.cycle(), poses, trial.collision_points());
    }

    /// Record `cycle` (after the cycles already recorded; an earlier or repeated cycle is
    /// ignored): each robot's `[x, y, heading]` (m, m, rad) and the points held, m.
    pub fn push(&mut self, cycle: u64, poses: impl Iterator<Item = [Real; 3]>, points: &[Vector]) {
        if self.last.as_ref().is_some_and(|(c, _)| *c >= cycle) {
            return;
        }
        let pose: Vec<[f32; 3]> = poses.collect();
        if cycle.is_multiple_of(self.rec.stride) {
            self.rec.cycles.push(cycle);
            self.rec.frames.push(pose.clone());
            if self.rec.frames.len() * self.rec.robots.max(1) > self.budget {
                self.rec.stride *= 2;
                let stride = self.rec.stride;
                let mut keep = self.rec.cycles.iter().map(|c| c.is_multiple_of(stride));
                self.rec.frames.retain(|_| keep.next().unwrap_or(false));
                self.rec.cycles.retain(|c| c.is_multiple_of(stride));
            }
        }
        self.last = Some((cycle, pose));
        // Points: exact births and deaths every cycle, whatever the stride.
        self.seen.clear();
        self.seen.extend(points.iter().map(|p| (p.x.to_bits(), p.y.to_bits())));
        for &key in &self.seen {
            self.alive.entry(key).or_insert_with(|| {
                self.rec.points.push(ReplayPoint {
                    point: [Real::from_bits(key.0), Real::from_bits(key.1)],
                    born: cycle,
                    gone: None,
                });
                self.rec.points.len() - 1
            });
        }
        // Every held point is now in `alive`; more entries than points held means some vanished.
        self.seen_set.clear();
        self.seen_set.extend(self.seen.iter().copied());
        if self.alive.len() > self.seen_set.len() {
            let (points, seen) = (&mut self.rec.points, &self.seen_set);
            self.alive.retain(|k, &mut i| {
                let keep = seen.contains(k);
                if !keep {
                    points[i].gone = Some(cycle);
                }
                keep
            });
        }
    }

    /// The recording, with the last observed cycle as its final frame.
    pub fn finish(mut self) -> Recording {
        if let Some((c, pose)) = self.last.take()
            && self.rec.cycles.last() != Some(&c)
        {
            self.rec.cycles.push(c);
            self.rec.frames.push(pose);
        }
        self.rec
    }
}

/// Run a trial of `controller` on `scenario` to its end with a [`Recorder`] of `budget`
/// robot-frames; returns its record (the same as [`crate::run_trial`]'s: the recorder only
/// observes) and the recording.
///
/// # Errors
/// As [`Trial::new`].
pub fn record_trial(
    scenario: &Scenario,
    controller: &mut dyn Controller,
    opts: &TrialOptions,
    budget: usize,
) -> Result<(TrialRecord, Recording), SimError> {
    let mut trial = Trial::new(scenario, controller, opts)?;
    let mut rec = Recorder::new(trial.robot_count(), trial.period() as f64, budget);
    rec.observe(&trial);
    while !trial.step().is_finished() {
        rec.observe(&trial);
    }
    rec.observe(&trial);
    Ok((trial.finish(), rec.finish()))
}

/// Labels shown in the page's side panel.
#[derive(Debug, Clone, Default)]
pub struct PageInfo<'a> {
    /// Page title (e.g. `barricade / sph-obs / seed 0`).
    pub title: &'a str,
    /// Scenario name.
    pub scenario: &'a str,
    /// Controller name.
    pub controller: &'a str,
    /// Robot profile name.
    pub profile: &'a str,
}

#[derive(Serialize)]
struct PageData<'a> {
    title: &'a str,
    scenario: &'a str,
    controller: &'a str,
    profile: &'a str,
    seed: u64,
    field: [Real; 2],
    start: [[Real; 2]; 2],
    goal: [Real; 2],
    goal_radius: Real,
    robot_radius: Real,
    obstacles: Vec<Vec<[Real; 2]>>,
    period_s: f64,
    stride: u64,
    cycles: &'a [u64],
    /// Per frame, flat `[x, y, heading]` per robot in units of `unit` m and mrad.
    unit: f64,
    frames: Vec<Vec<i32>>,
    points: &'a [ReplayPoint],
    outcome: Vec<(&'static str, String)>,
}

/// The replay page of one trial as HTML text: `scenario` and `record` give the field and
/// the side panel's outcome and metrics, `recording` the motion.
pub fn page(scenario: &Scenario, record: &TrialRecord, recording: &Recording, info: &PageInfo<'_>) -> String {
    // Positions quantised to 1/10,000 of the field's longer side (0.1 mm on the paper's 1 m
    // fields, well below a pixel), headings to mrad: integers keep the page small.
    let unit = (scenario.field.width.max(scenario.field.height) as f64 / 10_000.0).max(1e-6);
    let frames = recording
        .frames
        .iter()
        .map(|f| {
            f.iter()
                .flat_map(|p| {
                    [
                        (p[0] as f64 / unit).round() as i32,
                        (p[1] as f64 / unit).round() as i32,
                        (p[2] as f64 * 1000.0).round() as i32,
                    ]
                })
                .collect()
        })
        .collect();
    let opt = |v: Option<f64>, unit: &str| v.map_or_else(|| "—".to_owned(), |t| format!("{t:.2} {unit}"));
    let outcome = vec![
        (
            "outcome",
            if !record.valid {
                format!("invalid: {}", record.invalid_reason.as_deref().unwrap_or("?"))
            } else if record.success {
                "success".to_owned()
            } else if record.sim_time_s + 1e-9 < scenario.time_limit as f64 {
                "running (recorded part-way)".to_owned()
            } else {
                "time limit".to_owned()
            },
        ),
        ("time to goal", opt(record.time_to_goal_s, "s")),
        ("simulated time", format!("{:.1} s", record.sim_time_s)),
        ("mean path length", format!("{:.3} m", record.mean_path_length_m)),
        ("inferred collision points", record.collision_points_detected.to_string()),
        ("true contacts (walls)", format!("{} ({})", record.true_contacts, record.true_wall_contacts)),
        ("min inter-robot distance", format!("{:.4} m", record.min_inter_robot_distance_m)),
        ("robots in goal at the end", format!("{} / {}", record.robots_in_goal_final, recording.robots)),
        ("first all in goal", opt(record.first_all_in_goal_s, "s")),
        ("recording", format!("every {} cycle(s), {} frames", recording.stride, recording.cycles.len())),
    ];
    let data = PageData {
        title: info.title,
        scenario: info.scenario,
        controller: info.controller,
        profile: info.profile,
        seed: record.seed,
        field: [scenario.field.width, scenario.field.height],
        start: [scenario.start.min, scenario.start.max],
        goal: scenario.goal.point,
        goal_radius: scenario.goal.radius,
        robot_radius: ROBOT_RADIUS,
        obstacles: scenario
            .obstacles
            .iter()
            .flat_map(|o| o.outlines(48))
            .map(|poly| poly.iter().map(|p| [p[0], p[1]]).collect())
            .collect(),
        period_s: recording.period_s,
        stride: recording.stride,
        cycles: &recording.cycles,
        unit,
        frames,
        points: &recording.points,
        outcome,
    };
    // serde_json of plain numbers and strings does not fail; an empty object is the fallback
    // that the page reports as "no data".
    let json = serde_json::to_string(&data).unwrap_or_else(|_| "null".to_owned());
    // Inside <script>, "</" or "<!--" would change how the HTML parser reads the element; '<'
    // occurs only inside JSON strings, where "\u003c" means the same character.
    let json = json.replace('<', "\\u003c");
    let mut out = String::with_capacity(TEMPLATE.len() + json.len());
    match TEMPLATE.split_once(DATA_MARK) {
        Some((head, tail)) => {
            out.push_str(
                &head.replace("<title>Replay</title>", &format!("<title>{}</title>", escape(info.title))),
            );
            out.push_str(&json);
            out.push_str(tail);
        }
        None => out.push_str(TEMPLATE),
    }
    out
}

fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => {
                let _ = write!(o, "{c}");
            }
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ControllerFactory, ControllerSpec, RobotProfile, run_trial};
    use sph_core::registry::ControllerKind;

    fn short(name: &str, limit: Real) -> Scenario {
        let mut s = Scenario::builtin(name).expect("builtin");
        s.time_limit = limit;
        s
    }

    #[test]
    fn recording_does_not_change_the_trial_and_keeps_first_and_last_frames() {
        let s = short("barricade", 3.0);
        let spec = ControllerSpec::for_scenario(ControllerKind::SphObs, &s, "barricade").expect("spec");
        let opts = TrialOptions { profile: RobotProfile::IDEAL, seed: 3, record_trajectory: false };
        let plain = run_trial(&s, spec.build(8, 3).expect("build").as_mut(), &opts).expect("trial");
        let (rec, r) =
            record_trial(&s, spec.build(8, 3).expect("build").as_mut(), &opts, 8 * 7).expect("trial");
        assert_eq!(plain, rec);
        // 31 observed cycles (0..=30) under a 7-frame budget: stride 8 keeps 0, 8, 16, 24, and 30.
        assert_eq!(r.stride, 8);
        assert_eq!(r.cycles, vec![0, 8, 16, 24, 30]);
        assert_eq!(r.frames.len(), r.cycles.len());
        assert!(r.frames.iter().all(|f| f.len() == 8));
        assert!(r.frames.len() * 8 <= 8 * 7);
    }

    #[test]
    fn points_carry_their_birth_cycle_and_the_page_embeds_everything() {
        let s = short("dense_pillar", 20.0);
        let spec = ControllerSpec::for_scenario(ControllerKind::SphObs, &s, "dense_pillar").expect("spec");
        let opts = TrialOptions { profile: RobotProfile::IDEAL, seed: 0, record_trajectory: false };
        let (rec, r) =
            record_trial(&s, spec.build(8, 0).expect("build").as_mut(), &opts, DEFAULT_FRAME_BUDGET)
                .expect("trial");
        assert_eq!(r.stride, 1);
        assert!(!r.points.is_empty(), "the pillars are hit in 20 s");
        // Every point the record ends with is alive at the end, born at some cycle > 0.
        let alive: Vec<_> = r.points.iter().filter(|p| p.gone.is_none()).collect();
        assert_eq!(alive.len(), rec.collision_points.len());
        assert!(r.points.iter().all(|p| p.born > 0 && p.gone.is_none_or(|g| g > p.born)));
        let mut births: Vec<u64> = r.points.iter().map(|p| p.born).collect();
        births.dedup();
        assert!(births.len() > 1, "points appear over time, not all at once");
        let html =
            page(&s, &rec, &r, &PageInfo { title: "t <x>", scenario: "dense_pillar", ..Default::default() });
        assert!(html.contains("<title>t &lt;x&gt;</title>"));
        assert!(!html.contains(DATA_MARK));
        assert!(!html.contains("http://") && !html.contains("https://"), "no network");
        let start = html.find("id=\"replay-data\"").expect("data element");
        let json_start = html[start..].find('>').map(|i| start + i + 1).expect("tag end");
        let json_end = html[json_start..].find("</script>").map(|i| json_start + i).expect("end");
        let v: serde_json::Value = serde_json::from_str(&html[json_start..json_end]).expect("valid JSON");
        assert_eq!(v["frames"].as_array().map(|a| a.len()), Some(r.cycles.len()));
        assert_eq!(v["frames"][0].as_array().map(|a| a.len()), Some(8 * 3));
        assert_eq!(v["points"].as_array().map(|a| a.len()), Some(r.points.len()));
    }
}
