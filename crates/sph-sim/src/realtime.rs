//! The simulator's real-time factor: simulated seconds per wall-clock second of one trial,
//! everything of a control cycle included (the controller, the motor model, the physics
//! substeps, the contact detection and the trial's measurements and record).
//!
//! [`measure`] runs one trial of a field for a given simulated time in the caller's rayon
//! pool (the SPH step spreads over it, docs/scale.md §1) and times its setup (placement and
//! world) apart from its cycles. `sph-swarm bench --sim FIELD` prints it (docs/scale.md §5).

use std::time::Instant;

use serde::Serialize;

use crate::controllers::{ControllerFactory, ControllerSpec};
use crate::error::SimError;
use crate::profile::RobotProfile;
use crate::scenario::Scenario;
use crate::trial::{StepOutcome, Trial, TrialOptions};

/// One real-time measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealtimeReport {
    /// The controller's name.
    pub controller: String,
    /// Robots in the field.
    pub robots: usize,
    /// Threads of the rayon pool the trial ran in.
    pub threads: usize,
    /// Simulated time run, s (less than asked when the trial ended first).
    pub sim_time_s: f64,
    /// Wall time of the placement and the world's construction, s.
    pub setup_s: f64,
    /// Wall time of the control cycles and the final record, s.
    pub wall_s: f64,
    /// `sim_time_s / wall_s`: how many times faster than real time.
    pub realtime_factor: f64,
    /// How the trial stood at the end ("running" when the asked time ran out first).
    pub outcome: String,
    /// Fraction of the robots in the goal disc at the end.
    pub goal_fraction_final: f64,
}

/// Run one trial of `spec` on `scenario` (seed `seed`, robot model `profile`) for at most
/// `sim_time` simulated seconds and report its real-time factor. The trial runs in the
/// current rayon pool (`pool.install(|| measure(…))` sizes it); `threads` is recorded.
///
/// # Errors
/// A controller that cannot be built, or a placement that fails ([`Trial::new`]).
pub fn measure(
    scenario: &Scenario,
    spec: &ControllerSpec,
    profile: RobotProfile,
    seed: u64,
    sim_time: f64,
    threads: usize,
) -> Result<RealtimeReport, SimError> {
    let n = scenario.robots.count;
    let t0 = Instant::now();
    let controller = spec.build(n, seed)?;
    let opts = TrialOptions { profile, seed, record_trajectory: false };
    let mut trial = Trial::new(scenario, controller, &opts)?;
    let setup_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    // The cycle count is fixed up front so that the figure does not depend on float sums.
    let cycles = (sim_time / f64::from(trial.period())).round() as u64;
    while trial.cycle() < cycles && !trial.step().is_finished() {}
    let outcome = trial.outcome();
    let record = trial.finish();
    let wall_s = t1.elapsed().as_secs_f64();
    let in_goal = record.robots_in_goal_final;
    Ok(RealtimeReport {
        controller: spec.label(),
        robots: n,
        threads,
        sim_time_s: record.sim_time_s,
        setup_s,
        wall_s,
        realtime_factor: record.sim_time_s / wall_s.max(1e-9),
        outcome: match outcome {
            StepOutcome::Running => "running",
            StepOutcome::Success => "success",
            StepOutcome::TimeLimit => "time limit",
            StepOutcome::Invalid => "invalid",
        }
        .to_owned(),
        goal_fraction_final: if n > 0 { in_goal as f64 / n as f64 } else { 0.0 },
    })
}
