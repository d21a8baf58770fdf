//! The record of one trial ([`TrialRecord`]), the measurements it is built from
//! ([`TrialMeasurements`], [`EndState`]) and the one place it is put together
//! ([`TrialRecord::from_measurements`]).

use serde::{Deserialize, Serialize};
use sph_core::math::Real;
use sph_core::metrics;

use crate::formation::FormationRecord;

/// Everything measured in one trial.
///
/// The end-state fields after `final_positions` (`max_centroid_departure_m` …
/// `centroid_drift_final_m`) feed the suite's failure classification
/// ([`crate::suite::classify()`]); they are `#[serde(default)]`, so records written before them
/// (checkpoints, results files) still load, with zeros. `Default` is an empty, invalid-looking
/// record (seed 0, no success) for code that fills only some fields.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// The trial seed.
    pub seed: u64,
    /// All robots in the goal disc and slow enough, before the time limit, in a valid trial.
    pub success: bool,
    /// False when a NaN, a robot outside the walls or a controller error ended the trial.
    pub valid: bool,
    /// Why the trial is invalid.
    pub invalid_reason: Option<String>,
    /// Time of the first passing success test, s.
    pub time_to_goal_s: Option<f64>,
    /// Simulated time when the trial ended, s.
    pub sim_time_s: f64,
    /// Path length of each robot's body centre, sampled every control cycle, m.
    pub path_length_m: Vec<f64>,
    /// Mean of `path_length_m`, m.
    pub mean_path_length_m: f64,
    /// Number of collision points the controller holds at the end of the trial
    /// (`collision_points().len()`; points forgotten by free-space clearing are not counted).
    pub collision_points_detected: usize,
    /// The inferred collision points, m.
    pub collision_points: Vec<[Real; 2]>,
    /// Number of contact onsets between a robot and an obstacle or wall (ground truth).
    pub true_contacts: usize,
    /// Of `true_contacts`, those with the boundary walls.
    pub true_wall_contacts: usize,
    /// Smallest centre-to-centre distance between two robots over the trial (every cycle), m.
    pub min_inter_robot_distance_m: f64,
    /// Body centres at the end, m.
    pub final_positions: Vec<[Real; 2]>,
    /// Largest distance of the swarm's centroid (mean true body centre) outside the start
    /// rectangle over every measurement, m (0 while it stays inside).
    #[serde(default)]
    pub max_centroid_departure_m: f64,
    /// Robots whose body centre is in the goal disc at the end.
    #[serde(default)]
    pub robots_in_goal_final: usize,
    /// At the end, how far the robot farthest from the goal point is outside the goal disc,
    /// m: max over robots of (distance to the goal point − goal radius); ≤ 0 when every
    /// robot is in the disc.
    #[serde(default)]
    pub max_goal_excess_final_m: f64,
    /// The first time every robot was in the goal disc (whatever their speed), s.
    #[serde(default)]
    pub first_all_in_goal_s: Option<f64>,
    /// The largest robot speed over the last control cycle, m/s (the success test's speed).
    #[serde(default)]
    pub final_max_speed_mps: f64,
    /// How far the swarm's centroid moved over the last [`DRIFT_WINDOW_S`](super::DRIFT_WINDOW_S) of the trial (or
    /// the whole trial, if shorter): the distance between its positions at both ends of that
    /// window, m.
    #[serde(default)]
    pub centroid_drift_final_m: f64,
    /// Body centres every control cycle (`[cycle][robot]`), when requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Vec<Vec<[Real; 2]>>>,
    /// Large swarms (at least [`GOAL_FRACTION_MIN_ROBOTS`](super::GOAL_FRACTION_MIN_ROBOTS) robots): the fraction of robots
    /// whose body centre is in the goal disc, at the start and then every second of simulated
    /// time (every [`GOAL_FRACTION_EVERY`](super::GOAL_FRACTION_EVERY) control cycles). Empty for smaller swarms.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub goal_fraction: Vec<f32>,
    /// Large swarms: the first time at least 95 % of the robots were in the goal disc
    /// (whatever their speed), s; absent for smaller swarms and if it never happened.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_to_95_percent_in_goal_s: Option<f64>,
    /// Formation scenarios only: the formation metrics ([`crate::formation`]); absent from
    /// navigation records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<FormationRecord>,
}

/// What a trial measured: the input of [`TrialRecord::from_measurements`], the one place a
/// [`TrialRecord`] is put together (the simulator's [`Trial`](super::Trial) and the toio bridge's trials,
/// `sph_sim::toio::trial_record`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrialMeasurements {
    /// The trial seed.
    pub seed: u64,
    /// Why the trial is invalid (`None`: valid).
    pub invalid_reason: Option<String>,
    /// Time of the first passing success test, s (`None`: no success).
    pub time_to_goal_s: Option<f64>,
    /// Time when the trial ended, s.
    pub sim_time_s: f64,
    /// Path length of each robot, m.
    pub path_length_m: Vec<f64>,
    /// The controller's inferred collision points, m.
    pub collision_points: Vec<[Real; 2]>,
    /// Contact onsets with an obstacle or wall (ground truth; 0 when unknown).
    pub true_contacts: usize,
    /// Of those, with the walls.
    pub true_wall_contacts: usize,
    /// Smallest distance between two robots, m ([`PathMetrics::min_distance`](sph_core::metrics::PathMetrics::min_distance): infinite when
    /// never measured, recorded as 0).
    pub min_distance_m: f64,
    /// Body centres at the end, m.
    pub final_positions: Vec<[Real; 2]>,
    /// The end-state fields of the failure classification (`None`: not measured, left at
    /// their defaults).
    pub end_state: Option<EndState>,
    /// Body centres every control cycle, when recorded.
    pub trajectory: Option<Vec<Vec<[Real; 2]>>>,
    /// The formation metrics (formation scenarios only).
    pub formation: Option<FormationRecord>,
}

/// The end-state fields of a [`TrialRecord`] (see there), measured by the simulator only.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EndState {
    /// [`TrialRecord::max_centroid_departure_m`].
    pub max_centroid_departure_m: f64,
    /// [`TrialRecord::robots_in_goal_final`].
    pub robots_in_goal_final: usize,
    /// [`TrialRecord::max_goal_excess_final_m`].
    pub max_goal_excess_final_m: f64,
    /// [`TrialRecord::first_all_in_goal_s`].
    pub first_all_in_goal_s: Option<f64>,
    /// [`TrialRecord::goal_fraction`].
    pub goal_fraction: Vec<f32>,
    /// [`TrialRecord::time_to_95_percent_in_goal_s`].
    pub time_to_95_percent_in_goal_s: Option<f64>,
    /// [`TrialRecord::final_max_speed_mps`].
    pub final_max_speed_mps: f64,
    /// [`TrialRecord::centroid_drift_final_m`].
    pub centroid_drift_final_m: f64,
}

impl TrialRecord {
    /// The record of a trial that measured `m`: a success needs a valid trial and a time to
    /// goal (reported only when valid); the mean path and the count of points are derived.
    pub fn from_measurements(m: TrialMeasurements) -> TrialRecord {
        let valid = m.invalid_reason.is_none();
        let end = m.end_state.unwrap_or_default();
        TrialRecord {
            seed: m.seed,
            success: valid && m.time_to_goal_s.is_some(),
            valid,
            invalid_reason: m.invalid_reason,
            time_to_goal_s: if valid { m.time_to_goal_s } else { None },
            sim_time_s: m.sim_time_s,
            mean_path_length_m: metrics::mean(&m.path_length_m),
            path_length_m: m.path_length_m,
            collision_points_detected: m.collision_points.len(),
            collision_points: m.collision_points,
            true_contacts: m.true_contacts,
            true_wall_contacts: m.true_wall_contacts,
            min_inter_robot_distance_m: if m.min_distance_m.is_finite() { m.min_distance_m } else { 0.0 },
            final_positions: m.final_positions,
            max_centroid_departure_m: end.max_centroid_departure_m,
            robots_in_goal_final: end.robots_in_goal_final,
            max_goal_excess_final_m: end.max_goal_excess_final_m,
            first_all_in_goal_s: end.first_all_in_goal_s,
            final_max_speed_mps: end.final_max_speed_mps,
            centroid_drift_final_m: end.centroid_drift_final_m,
            trajectory: m.trajectory,
            goal_fraction: end.goal_fraction,
            time_to_95_percent_in_goal_s: end.time_to_95_percent_in_goal_s,
            formation: m.formation,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_without_the_end_state_fields_still_load() {
        let full = TrialRecord {
            seed: 3,
            valid: true,
            final_positions: vec![[0.1, 0.2]],
            max_centroid_departure_m: 0.4,
            robots_in_goal_final: 1,
            max_goal_excess_final_m: -0.1,
            first_all_in_goal_s: Some(12.5),
            final_max_speed_mps: 0.05,
            centroid_drift_final_m: 0.2,
            ..TrialRecord::default()
        };
        let mut v = serde_json::to_value(&full).unwrap();
        assert_eq!(serde_json::from_value::<TrialRecord>(v.clone()).unwrap(), full);
        let obj = v.as_object_mut().unwrap();
        for k in [
            "max_centroid_departure_m",
            "robots_in_goal_final",
            "max_goal_excess_final_m",
            "first_all_in_goal_s",
            "final_max_speed_mps",
            "centroid_drift_final_m",
        ] {
            assert!(obj.remove(k).is_some(), "{k}");
        }
        let old: TrialRecord = serde_json::from_value(v).unwrap();
        assert_eq!(
            old,
            TrialRecord { seed: 3, valid: true, final_positions: vec![[0.1, 0.2]], ..TrialRecord::default() }
        );
        // Unknown keys are still refused.
        let mut bad = serde_json::to_value(&full).unwrap();
        bad.as_object_mut().unwrap().insert("typo_m".into(), 1.0.into());
        assert!(serde_json::from_value::<TrialRecord>(bad).is_err());
    }
}
