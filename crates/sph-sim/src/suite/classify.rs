//! Why a trial failed, read from its [`TrialRecord`] alone.
//!
//! The causes are tested in this order; the first that holds is the trial's cause:
//!
//! 1. [`FailureCause::Invalid`]: the record is invalid (a non-finite pose, a robot outside the
//!    walls, a controller error).
//! 2. [`FailureCause::NeverLeftStart`]: the swarm's centroid never got more than
//!    [`NEVER_LEFT_START_M`] outside the start rectangle. (If no robot left it by more than
//!    that, the centroid did not either: the distance to a rectangle is convex.)
//! 3. [`FailureCause::OscillatingAtGoal`]: at the end every robot is in the goal disc or within
//!    [`NEAR_GOAL_MARGIN_M`] of it, yet the success test (disc and speed) never passed.
//! 4. [`FailureCause::SplitSwarm`]: at the end some robots are in the goal disc and at least
//!    one is held more than [`NEAR_GOAL_MARGIN_M`] outside it.
//! 5. [`FailureCause::TimeoutInPocket`]: none in the disc, and the centroid moved less than
//!    [`POCKET_DRIFT_M`] over the last [`DRIFT_WINDOW_S`] of the trial: the swarm is held
//!    in place away from the goal (a pocket, the concave side of an obstacle, a wall it cannot
//!    get round).
//! 6. [`FailureCause::TimeoutElsewhere`]: the rest: none in the disc and the swarm still
//!    moving at the end (wandering, circling an obstacle, too slow).
//!
//! Records written before the end-state fields existed load with zeros and would all read as
//! `never_left_start`; the suite only classifies records it ran itself.

use serde::{Deserialize, Serialize};

pub use crate::trial::DRIFT_WINDOW_S;
use crate::trial::TrialRecord;

/// How far the swarm's centroid must get outside the start rectangle to count as having left
/// it, m: 0.05 m, about one cap diameter (0.045 m). Robots jostled at placement or spreading
/// against a wall right at the start area move the centroid by less.
pub const NEVER_LEFT_START_M: f64 = 0.05;

/// How far outside the goal disc a robot may be at the end and still count as "at the goal",
/// m: 0.05 m, about one cap diameter, i.e. touching a robot that is inside the disc (a
/// swarm packed round the goal point whose outer ring is pushed just over the edge).
pub const NEAR_GOAL_MARGIN_M: f64 = 0.05;

/// The centroid moving less than this over the last [`DRIFT_WINDOW_S`] counts as held in
/// place, m: 0.05 m in 10 s, i.e. an average below 0.005 m/s, 2.5 % of the 0.2 m/s
/// top speed.
pub const POCKET_DRIFT_M: f64 = 0.05;

/// Why a trial did not succeed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureCause {
    /// The swarm's centroid never got more than [`NEVER_LEFT_START_M`] out of the start area.
    NeverLeftStart,
    /// Some robots in the goal disc at the end, others held away from it.
    SplitSwarm,
    /// Every robot in or next to the goal disc at the end, but the speed test never passed.
    OscillatingAtGoal,
    /// Nobody in the goal disc; the swarm held in place elsewhere.
    TimeoutInPocket,
    /// Nobody in the goal disc; the swarm still moving at the end.
    TimeoutElsewhere,
    /// The trial is invalid (`record.valid` false).
    Invalid,
}

impl FailureCause {
    /// Every cause, in report order.
    pub const ALL: [FailureCause; 6] = [
        FailureCause::NeverLeftStart,
        FailureCause::SplitSwarm,
        FailureCause::OscillatingAtGoal,
        FailureCause::TimeoutInPocket,
        FailureCause::TimeoutElsewhere,
        FailureCause::Invalid,
    ];

    /// The cause's name in results (`never_left_start`, …).
    pub fn name(self) -> &'static str {
        match self {
            FailureCause::NeverLeftStart => "never_left_start",
            FailureCause::SplitSwarm => "split_swarm",
            FailureCause::OscillatingAtGoal => "oscillating_at_goal",
            FailureCause::TimeoutInPocket => "timeout_in_pocket",
            FailureCause::TimeoutElsewhere => "timeout_elsewhere",
            FailureCause::Invalid => "invalid",
        }
    }
}

impl core::fmt::Display for FailureCause {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The cause of a failed trial (the order of the [module docs](self)); `None` for a success.
pub fn classify(record: &TrialRecord) -> Option<FailureCause> {
    if !record.valid {
        return Some(FailureCause::Invalid);
    }
    if record.success {
        return None;
    }
    let cause = if record.max_centroid_departure_m <= NEVER_LEFT_START_M {
        FailureCause::NeverLeftStart
    } else if record.max_goal_excess_final_m <= NEAR_GOAL_MARGIN_M {
        FailureCause::OscillatingAtGoal
    } else if record.robots_in_goal_final > 0 {
        FailureCause::SplitSwarm
    } else if record.centroid_drift_final_m < POCKET_DRIFT_M {
        FailureCause::TimeoutInPocket
    } else {
        FailureCause::TimeoutElsewhere
    };
    Some(cause)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valid failed record that left the start, ended far from the goal, still moving.
    fn failed() -> TrialRecord {
        TrialRecord {
            valid: true,
            success: false,
            sim_time_s: 100.0,
            final_positions: vec![[0.4, 0.45]; 8],
            max_centroid_departure_m: 0.2,
            robots_in_goal_final: 0,
            max_goal_excess_final_m: 0.25,
            final_max_speed_mps: 0.15,
            centroid_drift_final_m: 0.3,
            ..TrialRecord::default()
        }
    }

    #[test]
    fn each_cause() {
        assert_eq!(classify(&failed()), Some(FailureCause::TimeoutElsewhere));
        let r = TrialRecord { centroid_drift_final_m: 0.01, ..failed() };
        assert_eq!(classify(&r), Some(FailureCause::TimeoutInPocket));
        let r = TrialRecord { max_centroid_departure_m: 0.02, centroid_drift_final_m: 0.0, ..failed() };
        assert_eq!(classify(&r), Some(FailureCause::NeverLeftStart));
        let r = TrialRecord { robots_in_goal_final: 5, max_goal_excess_final_m: 0.3, ..failed() };
        assert_eq!(classify(&r), Some(FailureCause::SplitSwarm));
        let r = TrialRecord {
            robots_in_goal_final: 8,
            max_goal_excess_final_m: -0.02,
            first_all_in_goal_s: Some(20.0),
            final_max_speed_mps: 0.14,
            ..failed()
        };
        assert_eq!(classify(&r), Some(FailureCause::OscillatingAtGoal));
        // Nearly: seven in, the eighth 3 cm outside the disc.
        let r = TrialRecord { robots_in_goal_final: 7, max_goal_excess_final_m: 0.03, ..failed() };
        assert_eq!(classify(&r), Some(FailureCause::OscillatingAtGoal));
        let r = TrialRecord { valid: false, invalid_reason: Some("robot 3 outside".into()), ..failed() };
        assert_eq!(classify(&r), Some(FailureCause::Invalid));
        let r = TrialRecord { success: true, time_to_goal_s: Some(30.0), ..failed() };
        assert_eq!(classify(&r), None);
        // Invalid wins over everything, even a recorded success flag.
        let r = TrialRecord { valid: false, success: true, ..failed() };
        assert_eq!(classify(&r), Some(FailureCause::Invalid));
    }

    #[test]
    fn names_match_serde() {
        for c in FailureCause::ALL {
            assert_eq!(serde_json::to_value(c).unwrap(), serde_json::Value::from(c.name()));
        }
    }
}
