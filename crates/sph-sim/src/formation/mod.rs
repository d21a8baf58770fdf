//! Pattern formation: a scenario's `[formation]` shape sampled into one target per robot,
//! the matching of robots to targets, and the evaluator's own metrics (docs/formation.md).
//!
//! - `shape.rs`: sampling ([`sample`]): explicit points, a filled polygon on a hexagonal
//!   lattice, points evenly along a polyline.
//! - [`assign`]: the least-squared-distance matching (`lsap`, in an affine gauge).
//! - [`blocked`]: targets the controller's collision points show to be out of reach, moved to
//!   the nearest known free place.
//! - `metrics.rs`: the per-trial metrics ([`FormationRecord`]) and their summary over a batch
//!   ([`FormationSummary`]).
//!
//! A [`FormationRun`] is what a [`Trial`](crate::Trial) holds for a formation scenario: it
//! hands the controller one target per robot ([`Targets::PerRobot`](sph_core::controller::Targets))
//! and replaces the goal disc's test by the formation's: a trial succeeds when at least
//! `success_fraction` of the reachable targets have a robot's body centre within `tolerance`
//! and every robot is slower than `goal.speed_threshold`.
//!
//! **Reachable targets.** A robot's centre stays at least [`ROBOT_RADIUS`] from every obstacle
//! and wall, so a target is *unreachable* when it lies closer than `ROBOT_RADIUS − tolerance`
//! to an obstacle or wall, or inside one (the signed distance, judged against each obstacle
//! alone). The controllers are not told: they get every target, as a user's shape would give
//! them. The evaluator leaves unreachable targets out of the occupancy and the matched error
//! and reports their count.

use sph_core::controller::RobotObservation;
use sph_core::math::{Real, Vector};

use crate::convert::{na_from_array, vec_from_array};
use crate::error::SimError;
use crate::scenario::{Assignment, BlockedTargets, Formation, ROBOT_RADIUS, Scenario};
use blocked::BlockedRule;

pub mod assign;
pub mod blocked;
mod metrics;
mod shape;

pub use blocked::Relocation;
pub use metrics::{Evaluator, FormationRecord, FormationSummary, STUCK_AFTER_S};
pub use shape::{inside_polygon, sample};

/// Most robots of a formation scenario: the assignment's cost matrix has `n²` entries (8 B
/// each, 32 MB at 2,000) and the solver is `O(n³)`.
pub const MAX_FORMATION_ROBOTS: usize = 2000;

/// Control cycles between two solves of the `dynamic` assignment: 10 (1 s at the 0.1 s
/// period), long enough for the robots to move a few centimetres between solves, so a robot
/// does not trade targets back and forth every cycle.
pub const REASSIGN_EVERY: u64 = 10;

/// Hysteresis of the `dynamic` assignment, m² per robot: a new matching replaces the current
/// one only when it shortens the robots' mean squared distance to their targets by more than
/// this, (5 cm)². Without it, latency and noise on the measured positions trade targets back
/// and forth between robots passing an obstacle on either side (under the `toio` profile the
/// 8-robot ring fell from 41 to 26 of 50; docs/formation.md, "Assignment").
pub const REASSIGN_MARGIN: f64 = 0.0025;

/// A formation's targets and which of them a robot can reach.
#[derive(Debug, Clone, PartialEq)]
pub struct FormationTargets {
    /// One target per robot, m, in the shape's sample order.
    pub targets: Vec<[Real; 2]>,
    /// Whether each target is reachable (module docs).
    pub reachable: Vec<bool>,
}

impl FormationTargets {
    /// Sample `formation`'s shape for `scenario`'s robots and mark the reachable targets.
    ///
    /// # Errors
    /// [`SimError::Scenario`] (file `origin`) for a shape that cannot be sampled, naming the
    /// key under `formation.shape`.
    pub fn new(scenario: &Scenario, formation: &Formation, origin: &str) -> Result<Self, SimError> {
        let targets = sample(&formation.shape, scenario.robots.count)
            .map_err(|(key, m)| SimError::scenario(origin, format!("formation.shape.{key}"), m))?;
        let shapes = scenario.obstacle_shapes()?;
        let (w, h) = (scenario.field.width, scenario.field.height);
        let clear = ROBOT_RADIUS - formation.tolerance;
        let reachable = targets
            .iter()
            .map(|&t| {
                let edge = t[0].min(t[1]).min(w - t[0]).min(h - t[1]);
                let p = vec_from_array(t);
                edge >= clear
                    && shapes.iter().all(|(_, pose, shape)| {
                        let proj = shape.project_point(pose, p, false);
                        let d = (proj.point - p).length();
                        let signed = if proj.is_inside { -d } else { d };
                        signed >= clear
                    })
            })
            .collect();
        Ok(FormationTargets { targets, reachable })
    }

    /// How many targets no robot can reach.
    pub fn unreachable(&self) -> usize {
        self.reachable.iter().filter(|r| !**r).count()
    }
}

/// The `[formation]` rules of [`Scenario::validate`] (listed in [`crate::scenario`]).
///
/// # Errors
/// [`SimError::Scenario`] naming `origin`, the key and what was expected.
pub fn validate(scenario: &Scenario, f: &Formation, origin: &str) -> Result<(), SimError> {
    let err = |key: &str, m: String| Err(SimError::scenario(origin, key, m));
    let n = scenario.robots.count;
    if n > MAX_FORMATION_ROBOTS {
        return err(
            "robots.count",
            format!(
                "expected at most {MAX_FORMATION_ROBOTS} robots in a formation (sph_sim::formation::MAX_FORMATION_ROBOTS: the assignment's n² matrix), got {n}"
            ),
        );
    }
    if !(f.tolerance.is_finite() && f.tolerance > 0.0) {
        return err("formation.tolerance", format!("expected a distance > 0 m, got {}", f.tolerance));
    }
    if !(f.success_fraction.is_finite() && f.success_fraction > 0.0 && f.success_fraction <= 1.0) {
        return err(
            "formation.success_fraction",
            format!("expected a fraction in (0, 1], got {}", f.success_fraction),
        );
    }
    let t = FormationTargets::new(scenario, f, origin)?;
    let (w, h) = (scenario.field.width, scenario.field.height);
    if let Some((i, p)) =
        t.targets.iter().enumerate().find(|(_, p)| !(p[0] >= 0.0 && p[0] <= w && p[1] >= 0.0 && p[1] <= h))
    {
        return err(
            "formation.shape.points",
            format!("expected every target inside the field [0, {w}] × [0, {h}] m, got target {i} at {p:?}"),
        );
    }
    let d_min = 2.0 * ROBOT_RADIUS;
    for i in 0..t.targets.len() {
        for j in i + 1..t.targets.len() {
            let d = crate::trial::distance(t.targets[i], t.targets[j]);
            if d < d_min - 1e-6 {
                return err(
                    "formation.shape",
                    format!(
                        "expected targets at least the robot diameter {d_min} m apart (two caps cannot both cover closer ones), got targets {i} {:?} and {j} {:?} {d:.4} m apart; use a larger shape or fewer robots",
                        t.targets[i], t.targets[j]
                    ),
                );
            }
        }
    }
    if t.unreachable() == t.targets.len() {
        return err("formation.shape", "expected at least one target a robot can reach; every target lies in or against an obstacle or wall".to_owned());
    }
    Ok(())
}

/// A formation during a trial: the targets, the assignment the controller is given and the
/// evaluator.
#[derive(Debug, Clone)]
pub struct FormationRun {
    targets: FormationTargets,
    points: Vec<Vector>,
    mode: Assignment,
    /// Robot `i`'s target index.
    assignment: Vec<usize>,
    /// Robot `i`'s target, m (what the controller is handed).
    assigned: Vec<Vector>,
    /// The blocked-target rule (`None` for `blocked_targets = "keep"`).
    blocked: Option<BlockedRule>,
    evaluator: Evaluator,
}

impl FormationRun {
    /// The formation of `scenario` (which must have one), before any assignment.
    ///
    /// # Errors
    /// As [`FormationTargets::new`]; `SimError::Scenario` when the scenario has no formation.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let f = scenario
            .formation
            .as_ref()
            .ok_or_else(|| SimError::scenario(&scenario.name, "formation", "expected a [formation] table"))?;
        let targets = FormationTargets::new(scenario, f, &scenario.name)?;
        let points: Vec<Vector> = targets.targets.iter().map(|&t| na_from_array(t)).collect();
        let n = points.len();
        let blocked = match f.blocked_targets {
            BlockedTargets::Relocate => {
                Some(BlockedRule::new(&points, (scenario.field.width, scenario.field.height), f.tolerance))
            }
            BlockedTargets::Keep => None,
        };
        Ok(FormationRun {
            blocked,
            evaluator: Evaluator::new(
                &targets,
                f.tolerance,
                f.success_fraction,
                scenario.goal.speed_threshold,
            ),
            targets,
            assigned: points.clone(),
            points,
            mode: f.assignment,
            assignment: (0..n).collect(),
        })
    }

    /// Assign from the measured body centres of `observed` at control cycle `cycle`: at cycle 0
    /// for `hungarian` and `dynamic` (`fixed` keeps index order), and every
    /// [`REASSIGN_EVERY`] cycles after that for `dynamic`, which keeps its current matching
    /// unless the new one is better by [`REASSIGN_MARGIN`]. At each of those cycles, in every
    /// mode, the [blocked-target rule](blocked) first moves the targets that the controller's
    /// collision `points` (m) show to be out of reach. Returns whether it solved.
    ///
    /// # Errors
    /// [`AssignError`](assign::AssignError) for a non-finite measured position; the previous
    /// assignment is kept.
    pub fn update_assignment(
        &mut self,
        cycle: u64,
        observed: &[RobotObservation],
        points: &[Vector],
    ) -> Result<bool, assign::AssignError> {
        let at: Vec<Vector> = observed.iter().map(|o| o.position).collect();
        self.update_assignment_at(cycle, &at, points)
    }

    /// [`FormationRun::update_assignment`] from measured body centres `positions`, m.
    ///
    /// # Errors
    /// As [`FormationRun::update_assignment`].
    pub fn update_assignment_at(
        &mut self,
        cycle: u64,
        positions: &[Vector],
        points: &[Vector],
    ) -> Result<bool, assign::AssignError> {
        if let Some(rule) = self.blocked.as_mut() {
            rule.visit(positions);
        }
        if !cycle.is_multiple_of(REASSIGN_EVERY) || positions.len() != self.points.len() {
            return Ok(false);
        }
        let mut moved = 0;
        if let Some(rule) = self.blocked.as_mut()
            && positions.iter().all(|p| p.x.is_finite() && p.y.is_finite())
        {
            moved = rule.apply(cycle, positions, &mut self.points, points);
        }
        let due = match self.mode {
            Assignment::Fixed => false,
            Assignment::Hungarian => cycle == 0,
            Assignment::Dynamic => true,
        };
        if due {
            let next = assign::assign(positions, &self.points)?;
            let cost = |a: &[usize]| -> f64 {
                positions.iter().zip(a).map(|(p, &j)| (p - self.points[j]).norm_squared() as f64).sum()
            };
            if cycle == 0 || cost(&self.assignment) - cost(&next) > REASSIGN_MARGIN * positions.len() as f64 {
                self.assignment = next;
            }
        }
        if due || moved > 0 {
            for (a, &j) in self.assigned.iter_mut().zip(&self.assignment) {
                *a = self.points[j];
            }
        }
        Ok(due)
    }

    /// The targets the blocked-target rule has moved so far, in order (empty for
    /// `blocked_targets = "keep"`).
    pub fn relocations(&self) -> &[Relocation] {
        self.blocked.as_ref().map_or(&[], |b| b.moved())
    }

    /// Each robot's target, m, in robot order.
    pub fn assigned(&self) -> &[Vector] {
        &self.assigned
    }

    /// Each robot's target index into [`FormationRun::targets`].
    pub fn assignment(&self) -> &[usize] {
        &self.assignment
    }

    /// The targets and their reachability.
    pub fn targets(&self) -> &FormationTargets {
        &self.targets
    }

    /// The evaluator.
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// Measure the true body centres `positions` at time `time_s` (control cycle `cycle`,
    /// period `period_s`); returns whether the occupancy reaches `success_fraction` (the
    /// trial also needs every robot slow enough).
    pub fn measure(&mut self, cycle: u64, time_s: f64, period_s: f64, positions: &[Vector]) -> bool {
        self.evaluator.measure(cycle, time_s, period_s, positions)
    }

    /// The record of the trial with final true body centres `positions`.
    pub fn record(&self, positions: &[Vector]) -> FormationRecord {
        FormationRecord { relocated_targets: self.relocations().to_vec(), ..self.evaluator.record(positions) }
    }
}
