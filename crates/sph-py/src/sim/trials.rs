//! The `Trials` class and `run_trials`: the trials of one (scenario, controller) cell.

use std::sync::Arc;

use pyo3::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;
use sph_sim::{BatchJob, BatchOptions, RobotProfile, Scenario, SimError, TableRow, run_batch};

use super::{PyScenario, PyTrial, controller_arg, load_scenario, profile_arg, sim_err, to_py_json};
use crate::{conv, errors};

/// The trials of one (scenario, controller) cell and their summary: one Table I entry.
#[pyclass(name = "Trials", module = "sph_swarm", frozen)]
pub struct PyTrials {
    pub(super) row: TableRow,
    pub(super) scenario: Py<PyScenario>,
}

#[pymethods]
impl PyTrials {
    /// Fraction of trials that succeeded (the paper's reachability), in [0, 1].
    #[getter]
    fn reachability(&self) -> f64 {
        self.row.success_rate
    }

    /// Mean time to goal over the successful trials, s (None when none succeeded).
    #[getter]
    fn mean_time(&self) -> Option<f64> {
        self.row.mean_time_s
    }

    /// Number of successful trials.
    #[getter]
    fn successes(&self) -> usize {
        self.row.successes
    }

    /// Number of trials run.
    #[getter]
    fn trials(&self) -> usize {
        self.row.trials
    }

    /// Number of valid trials (no NaN, nobody outside the walls, no controller error).
    #[getter]
    fn valid_trials(&self) -> usize {
        self.row.valid_trials
    }

    /// Mean over trials of the mean path length per robot, m.
    #[getter]
    fn mean_path_length(&self) -> f64 {
        self.row.mean_path_length_m
    }

    /// Mean number of inferred collision points per trial.
    #[getter]
    fn mean_collision_points(&self) -> f64 {
        self.row.mean_collision_points
    }

    /// Mean number of true contact onsets per trial.
    #[getter]
    fn mean_true_contacts(&self) -> f64 {
        self.row.mean_true_contacts
    }

    /// Smallest inter-robot distance over all trials, m.
    #[getter]
    fn min_inter_robot_distance(&self) -> f64 {
        self.row.min_inter_robot_distance_m
    }

    /// The controller's name.
    #[getter]
    fn controller(&self) -> &str {
        &self.row.controller
    }

    /// The robot profile's name.
    #[getter]
    fn profile(&self) -> &str {
        &self.row.profile
    }

    /// The scenario.
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Py<PyScenario> {
        self.scenario.clone_ref(py)
    }

    /// Every trial's record, in seed order.
    #[getter]
    fn records(&self, py: Python<'_>) -> PyResult<Vec<Py<PyTrial>>> {
        self.row
            .records
            .iter()
            .map(|r| {
                Py::new(
                    py,
                    PyTrial { record: r.clone(), scenario: self.scenario.clone_ref(py), replay: None },
                )
            })
            .collect()
    }

    /// Formation scenarios: the row's formation means as a dict (`mean_occupancy`,
    /// `mean_t90_s`, `mean_matched_error_m`, `mean_hausdorff_m`, `mean_stuck_robots`,
    /// `unreachable_targets`); None for navigation.
    #[getter]
    fn formation<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.row.formation.as_ref().map(|f| to_py_json(py, f)).transpose()
    }

    /// The summary row with its records as a dict, exactly as in the command line's
    /// `run --json` results file (`rows[0]`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py_json(py, &self.row)
    }

    fn __len__(&self) -> usize {
        self.row.records.len()
    }

    fn __getitem__(&self, py: Python<'_>, index: isize) -> PyResult<PyTrial> {
        let n = self.row.records.len() as isize;
        let i = if index < 0 { index + n } else { index };
        if !(0..n).contains(&i) {
            return Err(pyo3::exceptions::PyIndexError::new_err("trial index out of range"));
        }
        Ok(PyTrial {
            record: self.row.records[i as usize].clone(),
            scenario: self.scenario.clone_ref(py),
            replay: None,
        })
    }

    fn __repr__(&self) -> String {
        let r = &self.row;
        let time = r.mean_time_s.map(|t| format!(", mean time {t:.2} s")).unwrap_or_default();
        format!(
            "<Trials {} / {} / {}: {}/{} reached ({:.0}%){time}>",
            r.scenario,
            r.controller,
            r.profile,
            r.successes,
            r.trials,
            100.0 * r.success_rate
        )
    }
}

/// Run `trials` trials of `controller` in `scenario` with the command line's protocol: trial k
/// uses seed `seed + k` for placement, noise and the controller; trials run in parallel and
/// the results do not depend on the thread count.
///
/// scenario: a Scenario or a name/path for load_scenario. controller: a name (built with the
/// scenario's `[controllers.<name>]` overrides and, under the toio profile, the link rule's
/// detector tolerance, like the command line) or a Controller (its kind and parameters as
/// given). profile: "ideal" or "toio".
/// record_trajectory keeps every robot's path in the records (for plotting). threads: worker
/// threads (default: all cores). The GIL is released while the trials run.
///
/// scenario_overrides: a dict merged over the scenario's tables, as its TOML file would have
/// them (`{"physics": {"friction": 0.3}, "controllers": {"sph-obs": {"h": 0.25}}}`), then
/// validated; ScenarioError names the key. profile_overrides: a dict merged over the named
/// profile's fields (`latency`, `latency_jitter`, `command_loss`, `nominal_latency`, `motor_tau`, `position_noise`,
/// `compensate`, `overdrive`, …; numbers must be >= 0); ParameterError names the key. The sweep package
/// (docs/sweeps.md) sets its axes through these two.
///
/// The result is the command line's: `run_trials(s, c, trials=t, seed=k, profile=p).to_dict()`
/// equals `rows[0]` of `sph-swarm run --scenario s --controller c --trials t --seed k --profile p
/// --json FILE`.
#[pyfunction]
#[pyo3(signature = (scenario, controller, *, trials = conv::TrialCount(50), seed = conv::Seed(0), profile = "ideal", record_trajectory = false, threads = None, scenario_overrides = None, profile_overrides = None))]
#[pyo3(
    text_signature = "(scenario, controller, *, trials=50, seed=0, profile='ideal', record_trajectory=False, threads=None, scenario_overrides=None, profile_overrides=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn run_trials(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    controller: &Bound<'_, PyAny>,
    trials: conv::TrialCount,
    seed: conv::Seed,
    profile: &str,
    record_trajectory: bool,
    threads: Option<&Bound<'_, PyAny>>,
    scenario_overrides: Option<&Bound<'_, PyAny>>,
    profile_overrides: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyTrials> {
    let trials = trials.0;
    let threads = match threads {
        Some(t) if !t.is_none() => match conv::non_negative(t, "threads")? {
            0 => return Err(errors::parameter(Some("threads"), "`threads` must be at least 1")),
            t => Some(t as usize),
        },
        _ => None,
    };
    let mut scenario_obj = match scenario.cast::<PyScenario>() {
        Ok(s) => s.clone().unbind(),
        Err(_) => Py::new(py, load_scenario(scenario)?)?,
    };
    if let Some(over) = scenario_overrides.filter(|o| !o.is_none()) {
        let overridden = {
            let base = scenario_obj.get();
            let origin = base.origin.clone();
            let merged: Scenario = merged_over(base.scenario.as_ref(), over, "scenario_overrides")
                .map_err(|(key, msg)| errors::scenario(&origin, key.as_deref(), msg))?;
            merged.validate(&origin).map_err(sim_err)?;
            PyScenario { scenario: Arc::new(merged), label: base.label.clone(), origin }
        };
        scenario_obj = Py::new(py, overridden)?;
    }
    let (s, label, origin) = {
        let s = scenario_obj.get();
        (s.scenario.clone(), s.label.clone(), s.origin.clone())
    };
    let mut profile = profile_arg(profile)?;
    if let Some(over) = profile_overrides.filter(|o| !o.is_none()) {
        profile = merged_over(&profile, over, "profile_overrides")
            .map_err(|(key, msg)| errors::parameter(key.as_deref(), msg))?;
        check_profile(&profile)?;
    }
    let spec = controller_arg(controller, &s, &origin, &profile)?;
    let opts = BatchOptions { trials, base_seed: seed.0, profile, record_trajectory };
    let config = serde_json::json!({ "command": "python run_trials" });
    let scenario_ref: &Scenario = &s;
    let result = py.detach(|| {
        errors::guard(|| -> Result<Vec<TableRow>, SimError> {
            let jobs = [BatchJob { scenario_name: label, scenario: scenario_ref.clone(), controller: &spec }];
            let run = || run_batch(&jobs, &opts, &config, None, &|| {});
            match threads {
                Some(t) => rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| SimError::Plot(format!("thread pool: {e}")))?
                    .install(run),
                None => run(),
            }
        })
    });
    let mut rows = match result {
        Ok(r) => r.map_err(sim_err)?,
        Err(panic) => return Err(errors::internal("run_trials", panic)),
    };
    let row = rows.pop().ok_or_else(|| errors::simulation("run_trials: no result"))?;
    Ok(PyTrials { row, scenario: scenario_obj })
}

/// `base` with the dict `over` merged over its serialised form by [`sph_sim::overrides::merge`]
/// (the merge scenario files and keyword parameters use) and deserialised back, so an unknown
/// key or a wrong type is an error. Errors: the key (`arg.path`) and the message.
fn merged_over<T: Serialize + DeserializeOwned>(
    base: &T,
    over: &Bound<'_, PyAny>,
    arg: &str,
) -> Result<T, (Option<String>, String)> {
    let fail = |m: String| (Some(arg.to_owned()), format!("`{arg}`: {m}"));
    if !over.is_instance_of::<pyo3::types::PyDict>() {
        return Err(fail("expected a dict".to_owned()));
    }
    // json.dumps: plain numbers, strings, bools, lists and dicts; NaN and infinity refused.
    let kwargs = pyo3::types::PyDict::new(over.py());
    kwargs.set_item("allow_nan", false).map_err(|e| fail(e.to_string()))?;
    let text: String = (|| -> PyResult<String> {
        over.py().import("json")?.getattr("dumps")?.call((over,), Some(&kwargs))?.extract()
    })()
    .map_err(|e| fail(format!("not plain JSON data ({e})")))?;
    let over: serde_json::Value = serde_json::from_str(&text).map_err(|e| fail(e.to_string()))?;
    let mut value =
        serde_json::to_value(base).map_err(|e| fail(format!("cannot serialise the defaults: {e}")))?;
    sph_sim::overrides::merge(&mut value, over);
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        (Some(format!("{arg}.{path}")), format!("`{arg}.{path}`: {}", e.inner().to_string().trim()))
    })
}

/// Every number of a profile is a length, a time, a speed or a count: none may be negative.
fn check_profile(profile: &RobotProfile) -> PyResult<()> {
    if let Err((field, message)) = profile.check_link() {
        let key = format!("profile_overrides.{field}");
        return Err(errors::parameter(Some(&key), format!("`{key}`: {message}")));
    }
    let value = serde_json::to_value(profile).map_err(|e| errors::simulation(e.to_string()))?;
    if let serde_json::Value::Object(fields) = value {
        for (key, v) in fields {
            if v.as_f64().is_some_and(|x| x < 0.0) {
                let key = format!("profile_overrides.{key}");
                return Err(errors::parameter(
                    Some(&key),
                    format!("`{key}`: expected a value >= 0, got {v}"),
                ));
            }
        }
    }
    Ok(())
}
