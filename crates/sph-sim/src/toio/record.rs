//! Bridge runs as simulator results: the [`TrialRecord`] of a bridge run (virtual or real
//! cubes), built by [`TrialRecord::from_measurements`] as the simulator's, and the bridge
//! configuration of a scenario.

use std::time::Duration;

use sph_core::math::Real;
use sph_toio::bridge::{BridgeConfig, BridgeReport, Outcome};
use sph_toio::mat::MatFrame;

use super::GroundTruth;
use crate::convert::na_from_array;
use crate::formation::FormationRun;
use crate::scenario::Scenario;
use crate::trial::{TrialMeasurements, TrialRecord};

/// The simulator's [`TrialRecord`] of a bridge run, so virtual and real runs write the same
/// results JSON and Fig. 4 plot as `sph-swarm run`.
///
/// Success, time, path lengths, distances and the trajectory are the bridge's, from
/// *measured* positions (a cube's missing samples repeat its last known position, or its
/// first, before it was seen). With `truth` (a virtual run) the contact counts are the
/// world's and a cube outside the walls makes the trial invalid; without it (real cubes)
/// they are 0. The simulator's end-state fields (`max_centroid_departure_m` …) are not
/// measured by the bridge and are left at their defaults.
///
/// With `formation` (a run with [`FormationRun`] as its
/// [`TargetPlan`](sph_toio::bridge::TargetPlan)) the record carries the formation metrics,
/// measured on the final measured positions as the simulator measures its true ones.
pub fn trial_record(
    report: &BridgeReport,
    seed: u64,
    truth: Option<&GroundTruth>,
    formation: Option<&FormationRun>,
) -> TrialRecord {
    let n = report.cubes.len();
    let mut invalid = match &report.outcome {
        Outcome::ControllerError(e) => Some(format!("controller error: {e}")),
        Outcome::Interrupted => Some(String::from("interrupted (Ctrl-C)")),
        Outcome::TargetError(e) => Some(format!("formation targets: {e}")),
        _ => None,
    };
    if invalid.is_none() && truth.is_some_and(|t| !t.inside_field) {
        invalid = Some(String::from("a cube left the field (outside the walls or not finite)"));
    }
    let first_seen: Vec<[Real; 2]> = (0..n)
        .map(|i| report.trajectory.iter().find_map(|row| row.get(i).copied().flatten()).unwrap_or([0.0, 0.0]))
        .collect();
    let mut last = first_seen.clone();
    let trajectory: Vec<Vec<[Real; 2]>> = report
        .trajectory
        .iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .map(|(i, p)| {
                    if let (Some(p), Some(l)) = (p, last.get_mut(i)) {
                        *l = *p;
                    }
                    last.get(i).copied().unwrap_or([0.0, 0.0])
                })
                .collect()
        })
        .collect();
    let period = report.period.as_secs_f64();
    let final_positions: Vec<[Real; 2]> =
        report.final_positions.iter().zip(&first_seen).map(|(p, f)| p.unwrap_or(*f)).collect();
    let formation =
        formation.map(|f| f.record(&final_positions.iter().map(|p| na_from_array(*p)).collect::<Vec<_>>()));
    let round = |t: f64| (t * 1e6).round() / 1e6;
    TrialRecord::from_measurements(TrialMeasurements {
        seed,
        invalid_reason: invalid,
        // Set exactly when the bridge's success test passed.
        time_to_goal_s: report.time_to_goal.map(|t| round(t.as_secs_f64())),
        sim_time_s: round(report.cycles as f64 * period),
        path_length_m: report.path_length.clone(),
        collision_points: report.collision_points.clone(),
        true_contacts: truth.map_or(0, |t| t.true_contacts),
        true_wall_contacts: truth.map_or(0, |t| t.true_wall_contacts),
        min_distance_m: report.min_distance,
        final_positions,
        end_state: None,
        trajectory: (!trajectory.is_empty()).then_some(trajectory),
        formation,
    })
}

/// A [`BridgeConfig`] for `scenario`: its goal, goal radius, speed threshold and time limit on
/// `frame`.
pub fn bridge_config(scenario: &Scenario, frame: MatFrame) -> BridgeConfig {
    let mut c = BridgeConfig::new(frame, scenario.goal.point);
    c.goal_radius = scenario.goal.radius;
    c.speed_threshold = scenario.goal.speed_threshold;
    c.time_limit = Duration::from_secs_f64(scenario.time_limit.max(0.0) as f64);
    c
}
