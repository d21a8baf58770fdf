//! The simulator: scenarios, a step-by-step `Simulation`, and batches of trials
//! (`run_trials`) with the command line's protocol and results. One file per Python class
//! (`scenario.rs`: Scenario, load_scenario, scenario_names; `trial.rs`: Trial; `trials.rs`:
//! Trials, run_trials; `simulation.rs`: Simulation); this file holds the error mapping and the
//! argument and array helpers they share.

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use sph_core::math::Real;
use sph_core::registry::ControllerKind;
use sph_sim::{ControllerSpec, ProfileName, RobotProfile, Scenario, SimError};

use crate::controller::{PyController, parse_kind};
use crate::{conv, errors};

mod commanded;
mod scenario;
mod simulation;
mod trial;
mod trials;

pub use commanded::PyCommandedSimulation;
pub use scenario::{PyScenario, load_scenario, scenario_names};
pub use simulation::PySimulation;
pub use trial::PyTrial;
pub use trials::{PyTrials, run_trials};

/// Map a [`SimError`] onto the exception tree.
pub fn sim_err(e: SimError) -> PyErr {
    let msg = e.to_string();
    match e {
        SimError::Scenario { file, key, .. } => {
            let key = (key != "<root>").then_some(key);
            errors::scenario(&file, key.as_deref(), msg)
        }
        SimError::UnknownScenario(name) => errors::scenario(&name, None, msg),
        SimError::Io { path, .. } => errors::scenario(&path.display().to_string(), None, msg),
        SimError::UnknownProfile(_) => errors::parameter(Some("profile"), msg),
        SimError::Controller {
            source: sph_core::error::CoreError::InvalidParameter { field, .. }, ..
        } => errors::parameter(Some(field), msg),
        _ => errors::simulation(msg),
    }
}

/// `json.loads(serde_json::to_string(value))`: the dict a results file would hold.
pub(super) fn to_py_json<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| errors::error(errors::Kind::Base, format!("encoding JSON: {e}"), &[]))?;
    py.import("json")?.getattr("loads")?.call1((text,))
}

/// `v` as an (N, 2) float64 array.
pub(super) fn pairs<'py>(py: Python<'py>, v: &[[Real; 2]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    conv::pairs_to_py(py, v.iter().copied())
}

/// A trajectory (one row of `n` body centres per control cycle) as a (T, n, 2) float64 array.
pub(super) fn trajectory_array<'py>(
    py: Python<'py>,
    t: &[Vec<[Real; 2]>],
    n: usize,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let flat: Vec<f64> =
        t.iter().flat_map(|row| row.iter().flat_map(|p| [p[0] as f64, p[1] as f64])).collect();
    PyArray1::from_vec(py, flat).reshape([t.len(), n, 2])
}

/// A Scenario, or a name/path for load_scenario: the scenario, its label and its origin.
pub(super) fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<(Arc<Scenario>, String, String)> {
    if let Ok(s) = obj.cast::<PyScenario>() {
        let s = s.get();
        return Ok((s.scenario.clone(), s.label.clone(), s.origin.clone()));
    }
    let s = load_scenario(obj)?;
    Ok((s.scenario, s.label, s.origin))
}

/// A controller name (built with the scenario's `[controllers.<name>]` overrides and, under a
/// latency-compensated `profile`, the link rule's detector tolerance, as the command line
/// does) or a Controller instance (its kind and parameters as given, rebuilt fresh).
pub(super) fn controller_arg(
    obj: &Bound<'_, PyAny>,
    scenario: &Scenario,
    origin: &str,
    profile: &RobotProfile,
) -> PyResult<ControllerSpec> {
    if let Ok(name) = obj.extract::<String>() {
        let kind: ControllerKind = parse_kind(&name)?;
        return ControllerSpec::for_scenario(kind, scenario, origin)
            .and_then(|spec| spec.for_profile(scenario, profile))
            .map_err(sim_err);
    }
    if let Ok(c) = obj.cast::<PyController>() {
        let c = c.borrow();
        let n = c.robot_count();
        if n != scenario.robots.count {
            return Err(errors::parameter(
                Some("controller"),
                format!("the controller drives {n} robots but the scenario has {}", scenario.robots.count),
            ));
        }
        // The trial drives every robot to the scenario's goal point: a controller built for
        // another goal would have it replaced without a word.
        let g = scenario.goal.point;
        let same = match c.goal() {
            crate::controller::Goal::Single(p) => (p.x - g[0]).abs() <= 1e-6 && (p.y - g[1]).abs() <= 1e-6,
            crate::controller::Goal::PerRobot(_) => false,
        };
        if !same {
            let had = match c.goal() {
                crate::controller::Goal::Single(p) => format!("goal [{}, {}]", p.x, p.y),
                crate::controller::Goal::PerRobot(_) => "one goal per robot".to_owned(),
            };
            return Err(errors::parameter(
                Some("controller"),
                format!(
                    "the controller was built with {had}, but the simulation drives every robot to the scenario's goal.point [{}, {}]: build it with goal=scenario.goal, or pass the controller's name",
                    g[0], g[1]
                ),
            ));
        }
        return Ok(ControllerSpec { kind: c.kind(), params: *c.controller_params() });
    }
    Err(PyTypeError::new_err("`controller` must be a controller name (str) or a Controller"))
}

/// A robot profile by name; ParameterError at `profile` for an unknown one.
pub(super) fn profile_arg(name: &str) -> PyResult<RobotProfile> {
    name.parse::<ProfileName>().map(|p| p.profile()).map_err(|_| {
        errors::parameter(
            Some("profile"),
            format!("unknown robot profile `{name}`: expected `ideal` or `toio`"),
        )
    })
}
