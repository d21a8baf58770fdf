//! The evaluator of a formation trial, independent of the controller's assignment: occupancy
//! and its times, the error under the evaluator's own optimal matching, the Hausdorff distance
//! and stuck robots.

use serde::{Deserialize, Serialize};
use sph_core::math::{Real, Vector};

use super::FormationTargets;
use super::assign::match_targets;
use crate::convert::na_from_array;

/// A robot is *stuck* once it has been slower than the goal's speed threshold and farther
/// than the tolerance from every target for more than this, s: 3 s, thirty control cycles,
/// far longer than a robot pauses to let a neighbour by.
pub const STUCK_AFTER_S: f64 = 3.0;

/// The formation metrics of one trial (the `formation` entry of a
/// [`TrialRecord`](crate::TrialRecord)).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormationRecord {
    /// Targets no robot can reach (left out of every figure below).
    pub unreachable_targets: usize,
    /// Fraction of the reachable targets with a robot's body centre within the tolerance, at
    /// the end.
    pub occupancy: f64,
    /// First time at least 90 % of the reachable targets were occupied (whatever the speeds),
    /// s.
    pub t90_s: Option<f64>,
    /// Mean distance between a reachable target and its robot at the end, under the matching
    /// of the reachable targets to distinct robots with the least sum of squared distances, m.
    pub matched_error_mean_m: f64,
    /// The largest of those distances, m.
    pub matched_error_max_m: f64,
    /// Hausdorff distance between the final body centres and the reachable targets, m.
    pub hausdorff_m: f64,
    /// Robots that were stuck ([`STUCK_AFTER_S`]) at some time of the trial.
    pub stuck_robots: usize,
    /// The targets the assignment moved because the swarm found them blocked
    /// ([`super::blocked`]), in order; the figures above still judge the shape's own targets.
    #[serde(default)]
    pub relocated_targets: Vec<super::Relocation>,
}

/// The formation columns of a [`TableRow`](crate::TableRow): means over its trials.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FormationSummary {
    /// Mean final occupancy.
    pub mean_occupancy: f64,
    /// Mean T90 over the trials that reached 90 % occupancy, s (`null` when none did).
    pub mean_t90_s: Option<f64>,
    /// Mean of the trials' mean matched error, m.
    pub mean_matched_error_m: f64,
    /// Mean Hausdorff distance, m.
    pub mean_hausdorff_m: f64,
    /// Mean number of stuck robots.
    pub mean_stuck_robots: f64,
    /// Unreachable targets of the field (the largest count of any trial).
    pub unreachable_targets: usize,
    /// Mean number of targets the blocked-target rule moved.
    #[serde(default)]
    pub mean_relocated_targets: f64,
}

impl FormationSummary {
    /// The summary of the trials' formation records (`None` when there are none).
    pub fn of<'a>(records: impl Iterator<Item = &'a FormationRecord>) -> Option<FormationSummary> {
        let recs: Vec<&FormationRecord> = records.collect();
        if recs.is_empty() {
            return None;
        }
        let n = recs.len() as f64;
        let mean = |f: &dyn Fn(&FormationRecord) -> f64| recs.iter().map(|r| f(r)).sum::<f64>() / n;
        let t90: Vec<f64> = recs.iter().filter_map(|r| r.t90_s).collect();
        Some(FormationSummary {
            mean_occupancy: mean(&|r| r.occupancy),
            mean_t90_s: (!t90.is_empty()).then(|| t90.iter().sum::<f64>() / t90.len() as f64),
            mean_matched_error_m: mean(&|r| r.matched_error_mean_m),
            mean_hausdorff_m: mean(&|r| r.hausdorff_m),
            mean_stuck_robots: mean(&|r| r.stuck_robots as f64),
            unreachable_targets: recs.iter().map(|r| r.unreachable_targets).max().unwrap_or(0),
            mean_relocated_targets: mean(&|r| r.relocated_targets.len() as f64),
        })
    }
}

/// The evaluator: fed the true body centres at every measurement.
#[derive(Debug, Clone)]
pub struct Evaluator {
    /// Every target, m.
    targets: Vec<Vector>,
    /// The reachable ones, m.
    reachable: Vec<Vector>,
    tolerance: Real,
    success_fraction: f64,
    speed_threshold: Real,
    prev: Vec<Vector>,
    /// Seconds each robot has been slow and off every target.
    still_s: Vec<f64>,
    stuck: Vec<bool>,
    occupancy: f64,
    t90: Option<f64>,
}

impl Evaluator {
    /// An evaluator of `targets` (occupied within `tolerance`, m; success at
    /// `success_fraction`; a robot slower than `speed_threshold`, m/s, counts as slow).
    pub fn new(
        targets: &FormationTargets,
        tolerance: Real,
        success_fraction: Real,
        speed_threshold: Real,
    ) -> Self {
        Evaluator {
            targets: targets.targets.iter().map(|&t| na_from_array(t)).collect(),
            reachable: targets
                .targets
                .iter()
                .zip(&targets.reachable)
                .filter(|(_, r)| **r)
                .map(|(&t, _)| na_from_array(t))
                .collect(),
            tolerance,
            success_fraction: success_fraction as f64,
            speed_threshold,
            prev: Vec::new(),
            still_s: Vec::new(),
            stuck: Vec::new(),
            occupancy: 0.0,
            t90: None,
        }
    }

    /// The fraction of reachable targets occupied at the last measurement.
    pub fn occupancy(&self) -> f64 {
        self.occupancy
    }

    /// T90 so far, s.
    pub fn t90_s(&self) -> Option<f64> {
        self.t90
    }

    /// Measure (see [`super::FormationRun::measure`]).
    pub fn measure(&mut self, cycle: u64, time_s: f64, period_s: f64, positions: &[Vector]) -> bool {
        let n = positions.len();
        if self.prev.len() != n {
            self.prev = positions.to_vec();
            self.still_s = vec![0.0; n];
            self.stuck = vec![false; n];
        }
        let tol2 = self.tolerance * self.tolerance;
        let occupied = self
            .reachable
            .iter()
            .filter(|t| positions.iter().any(|p| (p - *t).norm_squared() <= tol2))
            .count();
        self.occupancy =
            if self.reachable.is_empty() { 0.0 } else { occupied as f64 / self.reachable.len() as f64 };
        if self.occupancy >= 0.9 && self.t90.is_none() {
            self.t90 = Some(time_s);
        }
        if cycle > 0 {
            let robots = positions.iter().zip(&self.prev).zip(self.still_s.iter_mut().zip(&mut self.stuck));
            for ((p, prev), (still, stuck)) in robots {
                let speed = (p - prev).norm() as f64 / period_s;
                let off = self.targets.iter().all(|t| (p - t).norm_squared() > tol2);
                if speed < self.speed_threshold as f64 && off {
                    *still += period_s;
                    if *still > STUCK_AFTER_S + 1e-9 {
                        *stuck = true;
                    }
                } else {
                    *still = 0.0;
                }
            }
        }
        self.prev.copy_from_slice(positions);
        self.occupancy >= self.success_fraction
    }

    /// The record for final true body centres `positions` (the evaluator's matching is solved
    /// here, once).
    pub fn record(&self, positions: &[Vector]) -> FormationRecord {
        // Simulated and measured body centres are finite, so the matching exists; were one
        // not, no pair is reported rather than a made-up error.
        let matching = if self.reachable.len() <= positions.len() {
            match_targets(&self.reachable, positions).unwrap_or_default()
        } else {
            Vec::new()
        };
        let errors: Vec<f64> =
            matching.iter().zip(&self.reachable).map(|(&i, t)| (positions[i] - t).norm() as f64).collect();
        let nearest = |p: &Vector, set: &[Vector]| {
            set.iter().map(|q| (p - q).norm() as f64).fold(f64::INFINITY, f64::min)
        };
        let hausdorff = if self.reachable.is_empty() || positions.is_empty() {
            0.0
        } else {
            let a = positions.iter().map(|p| nearest(p, &self.reachable)).fold(0.0, f64::max);
            let b = self.reachable.iter().map(|t| nearest(t, positions)).fold(0.0, f64::max);
            a.max(b)
        };
        FormationRecord {
            unreachable_targets: self.targets.len() - self.reachable.len(),
            occupancy: self.occupancy,
            t90_s: self.t90,
            matched_error_mean_m: if errors.is_empty() {
                0.0
            } else {
                errors.iter().sum::<f64>() / errors.len() as f64
            },
            matched_error_max_m: errors.iter().copied().fold(0.0, f64::max),
            hausdorff_m: hausdorff,
            stuck_robots: self.stuck.iter().filter(|s| **s).count(),
            relocated_targets: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn targets(pts: &[[Real; 2]], reachable: &[bool]) -> FormationTargets {
        FormationTargets { targets: pts.to_vec(), reachable: reachable.to_vec() }
    }

    #[test]
    fn occupancy_t90_and_matching_leave_out_unreachable_targets() {
        let t = targets(&[[0.1, 0.1], [0.2, 0.1], [0.3, 0.1], [0.9, 0.9]], &[true, true, true, false]);
        let mut e = Evaluator::new(&t, 0.02, 0.95, 0.1);
        let far = [Vector::new(0.5, 0.5); 4];
        assert!(!e.measure(0, 0.0, 0.1, &far));
        assert_eq!(e.occupancy(), 0.0);
        // Two of the three reachable targets covered.
        let two =
            [Vector::new(0.1, 0.11), Vector::new(0.2, 0.1), Vector::new(0.5, 0.5), Vector::new(0.6, 0.5)];
        assert!(!e.measure(1, 0.1, 0.1, &two));
        assert!((e.occupancy() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(e.t90_s(), None);
        let all =
            [Vector::new(0.1, 0.1), Vector::new(0.2, 0.1), Vector::new(0.31, 0.1), Vector::new(0.8, 0.9)];
        assert!(e.measure(2, 0.2, 0.1, &all));
        assert_eq!(e.t90_s(), Some(0.2));
        let r = e.record(&all);
        assert_eq!(r.unreachable_targets, 1);
        assert_eq!(r.occupancy, 1.0);
        assert!((r.matched_error_max_m - 0.01).abs() < 1e-6, "{r:?}");
        assert!((r.matched_error_mean_m - 0.01 / 3.0).abs() < 1e-6);
        // The robot left by the unreachable target is 0.5 m from the nearest reachable one.
        let d = ((0.8f64 - 0.3).powi(2) + 0.8f64.powi(2)).sqrt();
        assert!((r.hausdorff_m - d).abs() < 1e-5, "{}", r.hausdorff_m);
    }

    #[test]
    fn stuck_needs_more_than_three_seconds_slow_and_off_target() {
        let t = targets(&[[0.1, 0.1], [0.2, 0.1]], &[true, true]);
        let mut e = Evaluator::new(&t, 0.02, 0.95, 0.1);
        let p = [Vector::new(0.1, 0.1), Vector::new(0.5, 0.5)];
        for k in 0..=30 {
            e.measure(k, k as f64 * 0.1, 0.1, &p);
        }
        assert_eq!(e.record(&p).stuck_robots, 0, "3.0 s is not more than 3 s");
        e.measure(31, 3.1, 0.1, &p);
        assert_eq!(e.record(&p).stuck_robots, 1, "the robot on its target is never stuck");
    }
}
