//! The `CommandedSimulation` class: one trial whose robots are driven by velocities given
//! from Python each cycle (the step API of the reinforcement-learning environments in
//! `sph_swarm.envs`; docs/rl.md).

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use sph_core::controller::{Command, Controller, Observation};
use sph_core::error::CoreError;
use sph_core::kinematics::DiffDrive;
use sph_core::math::{Real, Vector};
use sph_core::sph::SphParams;
use sph_sim::{Trial, TrialOptions};

use super::{PyScenario, PyTrial, load_scenario, profile_arg, scenario_arg, sim_err};
use crate::{conv, errors};

/// The "controller" of a commanded trial: it turns the velocities set from Python into wheel
/// speeds with the toio drive's conversion (eq. 15, saturated), at the paper's 0.1 s period.
struct Commanded {
    drive: DiffDrive,
    period: Real,
    velocities: Vec<Vector>,
}

impl Controller for Commanded {
    fn name(&self) -> &'static str {
        "commanded"
    }
    fn robot_count(&self) -> usize {
        self.velocities.len()
    }
    fn period(&self) -> Real {
        self.period
    }
    fn drive(&self) -> &DiffDrive {
        &self.drive
    }
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        for ((o, r), v) in out.iter_mut().zip(obs.robots).zip(&self.velocities) {
            *o = self.drive.command(r.heading, *v);
        }
        Ok(())
    }
    fn reset(&mut self) {
        self.velocities.iter_mut().for_each(|v| *v = Vector::zeros());
    }
}

struct State {
    trial: Trial<Commanded>,
    /// Measured effective centres at the previous measurement (for the observed velocity).
    prev_eff: Vec<Vector>,
    /// Observed effective-centre velocity over the last cycle, m/s.
    observed_v: Vec<Vector>,
}

/// One trial in the simulator whose robots follow velocities given each control cycle.
///
/// CommandedSimulation(scenario, *, seed=0, profile="ideal"): robots placed from `seed` as
/// Simulation and run_trials place them; `step(velocities)` runs one 0.1 s cycle with those
/// effective-centre velocities, (N, 2) m/s, converted to wheel speeds as the controllers
/// convert theirs (toio drive, 12.5 mm offset, wheels saturated at 0.32 m/s).
#[pyclass(name = "CommandedSimulation", module = "sph_swarm")]
pub struct PyCommandedSimulation {
    state: Mutex<State>,
    scenario: Py<PyScenario>,
    goal: Vector,
    goal_radius: Real,
    time_limit: f64,
}

fn eff(drive: &DiffDrive, t: &Trial<Commanded>, out: &mut Vec<Vector>) {
    out.clear();
    out.extend(t.observations().iter().map(|o| drive.effective_centre(o.position, o.heading)));
}

#[pymethods]
impl PyCommandedSimulation {
    #[new]
    #[pyo3(signature = (scenario, *, seed = conv::Seed(0), profile = "ideal"))]
    #[pyo3(text_signature = "(scenario, *, seed=0, profile='ideal')")]
    fn new(py: Python<'_>, scenario: &Bound<'_, PyAny>, seed: conv::Seed, profile: &str) -> PyResult<Self> {
        let scenario_obj = match scenario.cast::<PyScenario>() {
            Ok(s) => s.clone().unbind(),
            Err(_) => Py::new(py, load_scenario(scenario)?)?,
        };
        let (s, _, _) = scenario_arg(scenario_obj.bind(py).as_any())?;
        let profile = profile_arg(profile)?;
        let n = s.robots.count;
        let ctrl = Commanded {
            drive: DiffDrive::TOIO,
            period: SphParams::default().period,
            velocities: vec![Vector::zeros(); n],
        };
        let opts = TrialOptions { profile, seed: seed.0, record_trajectory: false };
        let trial = py
            .detach(|| errors::guard(|| Trial::new(&s, ctrl, &opts)))
            .map_err(|p| errors::internal("CommandedSimulation", p))?
            .map_err(sim_err)?;
        let mut prev_eff = Vec::with_capacity(n);
        eff(&DiffDrive::TOIO, &trial, &mut prev_eff);
        Ok(PyCommandedSimulation {
            state: Mutex::new(State { trial, prev_eff, observed_v: vec![Vector::zeros(); n] }),
            scenario: scenario_obj,
            goal: Vector::new(s.goal.point[0], s.goal.point[1]),
            goal_radius: s.goal.radius,
            time_limit: s.time_limit as f64,
        })
    }

    /// Run one control cycle with `velocities`, (N, 2) effective-centre velocities, m/s
    /// (finite). Returns `done`; does nothing once the trial has ended.
    fn step(&mut self, py: Python<'_>, velocities: &Bound<'_, PyAny>) -> PyResult<bool> {
        let st = self.state.get_mut().unwrap_or_else(|e| e.into_inner());
        let n = st.trial.robot_count();
        let v = conv::vectors(velocities, "velocities", Some(n))?;
        let State { trial, prev_eff, observed_v } = st;
        py.detach(|| {
            errors::guard(|| {
                if trial.is_finished() {
                    return true;
                }
                trial.controller_mut().velocities.copy_from_slice(&v);
                let done = trial.step().is_finished();
                let period = trial.period();
                for (i, o) in trial.observations().iter().enumerate() {
                    let e = DiffDrive::TOIO.effective_centre(o.position, o.heading);
                    observed_v[i] = (e - prev_eff[i]) / period;
                    prev_eff[i] = e;
                }
                done
            })
        })
        .map_err(|p| errors::internal("CommandedSimulation.step", p))
    }

    /// Per-robot observations, (N, 11 + 5 K) float32, from what a robot has (measured poses,
    /// never the obstacles): [x, y, h, cos h, sin h, observed vx, vy, commanded − observed
    /// vx, vy, goal − position x, y], then for the K nearest other robots within `radius` m,
    /// nearest first: [dx, dy, dvx, dvy, 1], zero-padded. Units m, m/s.
    #[pyo3(signature = (radius, neighbours))]
    fn observe<'py>(
        &self,
        py: Python<'py>,
        radius: f64,
        neighbours: usize,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(errors::parameter(Some("radius"), format!("`radius` must be ≥ 0 m, got {radius}")));
        }
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let obs = st.trial.observations();
        let cmds = st.trial.commands();
        let n = obs.len();
        let width = 11 + 5 * neighbours;
        let mut out = vec![0f32; n * width];
        let mut near: Vec<(Real, usize)> = Vec::with_capacity(n);
        let r2 = (radius * radius) as Real;
        for i in 0..n {
            let p = obs[i].position;
            let (s, c) = obs[i].heading.sin_cos();
            let v = st.observed_v[i];
            let gap = cmds[i].velocity - v;
            let g = self.goal - p;
            let row = &mut out[i * width..(i + 1) * width];
            row[..11].copy_from_slice(&[p.x, p.y, obs[i].heading, c, s, v.x, v.y, gap.x, gap.y, g.x, g.y]);
            if neighbours > 0 {
                near.clear();
                near.extend(
                    (0..n)
                        .filter(|&j| j != i)
                        .map(|j| ((obs[j].position - p).norm_squared(), j))
                        .filter(|d| d.0 <= r2),
                );
                near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                for (k, &(_, j)) in near.iter().take(neighbours).enumerate() {
                    let d = obs[j].position - p;
                    let dv = st.observed_v[j] - v;
                    row[11 + 5 * k..16 + 5 * k].copy_from_slice(&[d.x, d.y, dv.x, dv.y, 1.0]);
                }
            }
        }
        let arr = PyArray1::from_vec(py, out);
        arr.reshape([n, width])
    }

    /// Measured body centres (what the robots report), (N, 2), m.
    #[getter]
    fn observed_positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let p: Vec<Vector> = st.trial.observations().iter().map(|o| o.position).collect();
        conv::vectors_to_py(py, &p)
    }

    /// Measured headings, (N,), rad.
    #[getter]
    fn observed_headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        PyArray1::from_vec(py, st.trial.observations().iter().map(|o| o.heading as f64).collect())
    }

    /// True body centres, (N, 2), m (for rewards and evaluation; robots never see them).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        conv::vectors_to_py(py, self.state.lock().unwrap_or_else(|e| e.into_inner()).trial.positions())
    }

    /// Distance from each robot's true body centre to the goal point, (N,), m (the reward's
    /// progress term).
    #[getter]
    fn goal_distances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        PyArray1::from_vec(py, st.trial.positions().iter().map(|p| (self.goal - p).norm() as f64).collect())
    }

    /// Which robots touched an obstacle or wall during the last cycle (ground truth), (N,).
    #[getter]
    fn in_contact<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        PyArray1::from_vec(py, st.trial.contacts().iter().map(Option::is_some).collect())
    }

    /// Number of robots.
    #[getter]
    fn robot_count(&self) -> usize {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).trial.robot_count()
    }

    /// The goal point, m.
    #[getter]
    fn goal(&self) -> (f64, f64) {
        (self.goal.x as f64, self.goal.y as f64)
    }

    /// The goal radius, m.
    #[getter]
    fn goal_radius(&self) -> f64 {
        self.goal_radius as f64
    }

    /// The scenario's time limit, s.
    #[getter]
    fn time_limit(&self) -> f64 {
        self.time_limit
    }

    /// The control period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).trial.period() as f64
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).trial.time()
    }

    /// How the trial stands: "running", "success", "time_limit" or "invalid".
    #[getter]
    fn outcome(&self) -> &'static str {
        use sph_sim::StepOutcome as O;
        match self.state.lock().unwrap_or_else(|e| e.into_inner()).trial.outcome() {
            O::Running => "running",
            O::Success => "success",
            O::TimeLimit => "time_limit",
            O::Invalid => "invalid",
        }
    }

    /// Why the trial is invalid, or None.
    #[getter]
    fn invalid_reason(&self) -> Option<String> {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).trial.invalid_reason().map(str::to_owned)
    }

    /// The record so far (final once done), as run_trials reports trials.
    fn record(&self, py: Python<'_>) -> PyTrial {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        PyTrial { record: st.trial.record(), scenario: self.scenario.clone_ref(py), replay: None }
    }
}
