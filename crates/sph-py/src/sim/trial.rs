//! The `Trial` class: the record of one trial.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use sph_sim::TrialRecord;
use sph_sim::replay::{PageInfo, Recording, page};

use super::{PyScenario, pairs, to_py_json, trajectory_array};

/// The record of one trial (what the command line's results file holds per trial).
#[pyclass(name = "Trial", module = "sph_swarm", frozen)]
pub struct PyTrial {
    pub(super) record: TrialRecord,
    pub(super) scenario: Py<PyScenario>,
    /// What the replay page needs, for records of a `Simulation` (None for run_trials').
    pub(super) replay: Option<Arc<ReplayData>>,
}

/// A `Simulation`'s recording and the labels of its replay page.
pub struct ReplayData {
    pub(super) recording: Recording,
    pub(super) controller: &'static str,
    pub(super) profile: String,
}

#[pymethods]
impl PyTrial {
    /// The trial seed (placement, headings, noise, and the controller's randomness).
    #[getter]
    fn seed(&self) -> u64 {
        self.record.seed
    }

    /// Every robot in the goal disc and slow enough before the time limit, in a valid trial.
    #[getter]
    fn success(&self) -> bool {
        self.record.success
    }

    /// False when a NaN, a robot outside the walls or a controller error ended the trial.
    #[getter]
    fn valid(&self) -> bool {
        self.record.valid
    }

    /// Why the trial is invalid (None when valid).
    #[getter]
    fn invalid_reason(&self) -> Option<&str> {
        self.record.invalid_reason.as_deref()
    }

    /// Formation scenarios: the formation metrics as a dict (`occupancy`, `t90_s`,
    /// `matched_error_mean_m`, `matched_error_max_m`, `hausdorff_m`, `stuck_robots`,
    /// `unreachable_targets`), as in the results file; None for navigation.
    #[getter]
    fn formation<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.record.formation.as_ref().map(|f| to_py_json(py, f)).transpose()
    }

    /// Time of the first passing success test, s (None without success).
    #[getter]
    fn time_to_goal(&self) -> Option<f64> {
        self.record.time_to_goal_s
    }

    /// Simulated time when the trial ended, s.
    #[getter]
    fn sim_time(&self) -> f64 {
        self.record.sim_time_s
    }

    /// Path length of each robot's body centre, (N,), m.
    #[getter]
    fn path_lengths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.record.path_length_m)
    }

    /// Mean path length per robot, m.
    #[getter]
    fn mean_path_length(&self) -> f64 {
        self.record.mean_path_length_m
    }

    /// The collision points the controller inferred, (M, 2), m.
    #[getter]
    fn collision_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pairs(py, &self.record.collision_points)
    }

    /// Number of true contact onsets with obstacles and walls (ground truth).
    #[getter]
    fn true_contacts(&self) -> usize {
        self.record.true_contacts
    }

    /// Of true_contacts, those with the boundary walls.
    #[getter]
    fn true_wall_contacts(&self) -> usize {
        self.record.true_wall_contacts
    }

    /// Smallest centre-to-centre distance between two robots over the trial, m.
    #[getter]
    fn min_inter_robot_distance(&self) -> f64 {
        self.record.min_inter_robot_distance_m
    }

    /// Body centres at the end, (N, 2), m.
    #[getter]
    fn final_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        pairs(py, &self.record.final_positions)
    }

    /// Largest distance of the swarm's centroid outside the start rectangle over the trial, m.
    #[getter]
    fn max_centroid_departure(&self) -> f64 {
        self.record.max_centroid_departure_m
    }

    /// Robots whose body centre is in the goal disc at the end.
    #[getter]
    fn robots_in_goal_final(&self) -> usize {
        self.record.robots_in_goal_final
    }

    /// At the end, max over robots of (distance to the goal point - goal radius), m (<= 0
    /// when every robot is in the disc).
    #[getter]
    fn max_goal_excess_final(&self) -> f64 {
        self.record.max_goal_excess_final_m
    }

    /// The first time every robot was in the goal disc, whatever their speed, s (else None).
    #[getter]
    fn first_all_in_goal(&self) -> Option<f64> {
        self.record.first_all_in_goal_s
    }

    /// The largest robot speed over the last control cycle, m/s.
    #[getter]
    fn final_max_speed(&self) -> f64 {
        self.record.final_max_speed_mps
    }

    /// How far the swarm's centroid moved over the last 10 s of the trial, m.
    #[getter]
    fn centroid_drift_final(&self) -> f64 {
        self.record.centroid_drift_final_m
    }

    /// Why the trial failed, as the suite classifies it ("never_left_start", "split_swarm",
    /// "oscillating_at_goal", "timeout_in_pocket", "timeout_elsewhere", "invalid"); None for
    /// a success.
    #[getter]
    fn failure_cause(&self) -> Option<&'static str> {
        sph_sim::suite::classify(&self.record).map(|c| c.name())
    }

    /// Body centres every control cycle, (T, N, 2), m, when recorded (else None).
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray3<f64>>>> {
        self.record
            .trajectory
            .as_ref()
            .map(|t| trajectory_array(py, t, self.record.final_positions.len()))
            .transpose()
    }

    /// The scenario the trial ran in.
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Py<PyScenario> {
        self.scenario.clone_ref(py)
    }

    /// Write the trial's replay page (one self-contained HTML file, docs/replay.md) to `path`.
    ///
    /// Only records from `Simulation.record()` / `Simulation.run()` carry the recording; for a
    /// record of run_trials, replay it with `Simulation(scenario, controller, seed=trial.seed)`.
    fn to_html(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let Some(data) = &self.replay else {
            return Err(PyValueError::new_err(format!(
                "Trial.to_html: the record of seed {} has no recording (only Simulation.record() and \
                 Simulation.run() records have one); run Simulation(scenario, controller, seed={}) \
                 to the end and call to_html on its record",
                self.record.seed, self.record.seed
            )));
        };
        let scenario = self.scenario.get();
        let label = scenario.label.clone();
        let title = format!("{label} / {} / {} / seed {}", data.controller, data.profile, self.record.seed);
        let info =
            PageInfo { title: &title, scenario: &label, controller: data.controller, profile: &data.profile };
        let html = py.detach(|| page(&scenario.scenario, &self.record, &data.recording, &info));
        sph_sim::write_atomic(&path, html.as_bytes())
            .map_err(|e| PyOSError::new_err(format!("Trial.to_html: writing {}: {e}", path.display())))
    }

    /// The record as a dict, exactly as the command line's results file has it.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py_json(py, &self.record)
    }

    fn __repr__(&self) -> String {
        let r = &self.record;
        match (r.valid, r.time_to_goal_s) {
            (false, _) => {
                format!("<Trial seed {}: invalid ({})>", r.seed, r.invalid_reason.as_deref().unwrap_or(""))
            }
            (true, Some(t)) => format!("<Trial seed {}: goal in {t} s>", r.seed),
            (true, None) => format!("<Trial seed {}: no success in {} s>", r.seed, r.sim_time_s),
        }
    }
}
