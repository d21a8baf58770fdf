//! The `Simulation` class: one trial, a control cycle at a time.

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use sph_core::controller::Controller;
use sph_sim::replay::{DEFAULT_FRAME_BUDGET, Recorder};
use sph_sim::{ControllerFactory, Trial, TrialOptions};

use super::trial::ReplayData;
use super::{
    PyScenario, PyTrial, controller_arg, load_scenario, profile_arg, scenario_arg, sim_err, trajectory_array,
};
use crate::{conv, errors};

/// The trial a Simulation steps: sph-sim's own trial loop, over the controller it owns.
type SimState = Trial<Box<dyn Controller>>;

/// One trial in the simulator, a control cycle at a time.
///
/// Simulation(scenario, controller, *, seed=0, profile="ideal"): scenario is a Scenario or a
/// name/path; controller a name (with the scenario's overrides and, under the toio profile, the
/// link rule's detector tolerance) or a Controller (rebuilt from
/// its kind and parameters with this seed). The robots are placed from `seed` as trial `seed`
/// of run_trials places them, and running to the end gives the same record.
#[pyclass(name = "Simulation", module = "sph_swarm")]
pub struct PySimulation {
    // A Mutex only to make the class Sync; `&mut self` methods use `get_mut`.
    state: Mutex<SimState>,
    pub(super) scenario: Py<PyScenario>,
    controller_name: &'static str,
    profile_name: String,
    /// The replay page's recording (observes only: no number of the trial depends on it).
    recorder: Recorder,
}

impl PySimulation {
    fn state(&self) -> std::sync::MutexGuard<'_, SimState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (scenario, controller, *, seed = conv::Seed(0), profile = "ideal"))]
    #[pyo3(text_signature = "(scenario, controller, *, seed=0, profile='ideal')")]
    fn new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        controller: &Bound<'_, PyAny>,
        seed: conv::Seed,
        profile: &str,
    ) -> PyResult<Self> {
        let scenario_obj = match scenario.cast::<PyScenario>() {
            Ok(s) => s.clone().unbind(),
            Err(_) => Py::new(py, load_scenario(scenario)?)?,
        };
        let (s, _, origin) = scenario_arg(scenario_obj.bind(py).as_any())?;
        let profile = profile_arg(profile)?;
        let spec = controller_arg(controller, &s, &origin, &profile)?;
        let ctrl = spec.build(s.robots.count, seed.0).map_err(sim_err)?;
        let controller_name = ctrl.name();
        // The trajectory is always kept: `trajectory` and `record()` return it.
        let opts = TrialOptions { profile, seed: seed.0, record_trajectory: true };
        let state = py
            .detach(|| errors::guard(|| SimState::new(&s, ctrl, &opts)))
            .map_err(|p| errors::internal("Simulation", p))?
            .map_err(sim_err)?;
        let mut recorder = Recorder::new(state.robot_count(), state.period() as f64, DEFAULT_FRAME_BUDGET);
        recorder.observe(&state);
        Ok(PySimulation {
            state: Mutex::new(state),
            scenario: scenario_obj,
            controller_name,
            profile_name: profile.name.to_string(),
            recorder,
        })
    }

    /// Advance one control cycle (controller, motors, physics). Returns `done`; does nothing
    /// once the trial has ended.
    fn step(&mut self, py: Python<'_>) -> PyResult<bool> {
        let st = self.state.get_mut().unwrap_or_else(|e| e.into_inner());
        let rec = &mut self.recorder;
        let outcome = py
            .detach(|| {
                errors::guard(|| {
                    let o = st.step();
                    rec.observe(st);
                    o
                })
            })
            .map_err(|p| errors::internal("Simulation.step", p))?;
        Ok(outcome.is_finished())
    }

    /// Run to the end of the trial (success, time limit or invalid) and return its record.
    fn run(&mut self, py: Python<'_>) -> PyResult<PyTrial> {
        let st = self.state.get_mut().unwrap_or_else(|e| e.into_inner());
        let rec = &mut self.recorder;
        py.detach(|| {
            errors::guard(|| {
                while !st.step().is_finished() {
                    rec.observe(st);
                }
                rec.observe(st);
            })
        })
        .map_err(|p| errors::internal("Simulation.run", p))?;
        self.record(py)
    }

    /// The record so far (final once done), with the trajectory and the recording its
    /// `to_html` writes a replay page from.
    fn record(&self, py: Python<'_>) -> PyResult<PyTrial> {
        let replay = ReplayData {
            recording: self.recorder.clone().finish(),
            controller: self.controller_name,
            profile: self.profile_name.clone(),
        };
        Ok(PyTrial {
            record: self.state().record(),
            scenario: self.scenario.clone_ref(py),
            replay: Some(std::sync::Arc::new(replay)),
        })
    }

    /// True body centres now, (N, 2), m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        conv::vectors_to_py(py, self.state().positions())
    }

    /// True headings now, (N,), rad.
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let h: Vec<f64> = self.state().headings().iter().map(|&x| x as f64).collect();
        PyArray1::from_vec(py, h)
    }

    /// The collision points the controller has inferred so far, (M, 2), m.
    #[getter]
    fn collision_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        conv::vectors_to_py(py, self.state().collision_points())
    }

    /// Formation scenarios: each robot's target now, (N, 2), m (what the controller is
    /// handed; None for navigation).
    #[getter]
    fn targets<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.state().formation().map(|f| conv::vectors_to_py(py, f.assigned())).transpose()
    }

    /// Formation scenarios: the fraction of reachable targets occupied at the last
    /// measurement (None for navigation).
    #[getter]
    fn occupancy(&self) -> Option<f64> {
        self.state().formation().map(|f| f.evaluator().occupancy())
    }

    /// Body centres every control cycle so far, (T, N, 2), m (T = cycles + 1).
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let st = self.state();
        trajectory_array(py, st.trajectory().unwrap_or_default(), st.robot_count())
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.state().time()
    }

    /// Whether the trial has ended (success, time limit, or invalid).
    #[getter]
    fn done(&self) -> bool {
        self.state().is_finished()
    }

    /// Whether the success test has passed (all robots in the goal disc and slow enough).
    #[getter]
    fn success(&self) -> bool {
        self.state().is_success()
    }

    /// False once a NaN, a robot outside the walls or a controller error ended the trial.
    #[getter]
    fn valid(&self) -> bool {
        self.state().is_valid()
    }

    /// The trial seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.state().seed()
    }

    /// The controller's name.
    #[getter]
    fn controller(&self) -> &'static str {
        self.controller_name
    }

    /// The scenario.
    #[getter]
    fn scenario(&self, py: Python<'_>) -> Py<PyScenario> {
        self.scenario.clone_ref(py)
    }

    fn __repr__(&self) -> String {
        let st = self.state();
        format!(
            "<Simulation {} / {} / seed {}: t = {} s{}>",
            self.scenario.get().label,
            self.controller_name,
            st.seed(),
            st.time(),
            if st.is_finished() { ", done" } else { "" }
        )
    }
}
