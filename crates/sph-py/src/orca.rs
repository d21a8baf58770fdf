//! `Orca`: the ORCA crowd simulator with RVO2's API (a port of `RVO::RVOSimulator`).

use numpy::PyArray2;
use pyo3::prelude::*;
use sph_core::math::{Real, Vector};
use sph_core::orca::{AgentParams, OrcaSimulator};

use crate::{conv, errors};

/// The ORCA crowd simulator of RVO2 2.0.3 (an f32 port with RVO2's results).
///
/// Orca(time_step, neighbor_dist, max_neighbors, time_horizon, time_horizon_obst, radius,
/// max_speed): the arguments of RVO2's RVOSimulator constructor; every agent gets these
/// parameters. Add agents with add_agents and obstacles with add_obstacle (counter-clockwise
/// vertices, RVO2's convention; obstacles are processed before the next step), set the
/// preferred velocities, then step().
#[pyclass(name = "Orca", module = "sph_swarm")]
pub struct PyOrca {
    sim: OrcaSimulator,
}

fn real(x: f64, name: &str) -> PyResult<Real> {
    let r = x as Real;
    if r.is_finite() {
        Ok(r)
    } else {
        Err(errors::parameter(
            Some(name),
            format!("invalid parameter `{name}` = {x}: expected a finite number"),
        ))
    }
}

#[pymethods]
impl PyOrca {
    #[new]
    fn new(
        time_step: f64,
        neighbor_dist: f64,
        max_neighbors: &Bound<'_, PyAny>,
        time_horizon: f64,
        time_horizon_obst: f64,
        radius: f64,
        max_speed: f64,
    ) -> PyResult<Self> {
        let time_step = real(time_step, "time_step")?;
        if time_step <= 0.0 {
            return Err(errors::parameter(
                Some("time_step"),
                format!("invalid parameter `time_step` = {time_step}: expected > 0 s"),
            ));
        }
        let max_neighbors = usize::try_from(conv::non_negative(max_neighbors, "max_neighbors")?)
            .map_err(|_| errors::parameter(Some("max_neighbors"), "`max_neighbors` is too large"))?;
        let params = AgentParams {
            neighbor_dist: real(neighbor_dist, "neighbor_dist")?,
            max_neighbors,
            time_horizon: real(time_horizon, "time_horizon")?,
            time_horizon_obst: real(time_horizon_obst, "time_horizon_obst")?,
            radius: real(radius, "radius")?,
            max_speed: real(max_speed, "max_speed")?,
        };
        params.validate().map_err(errors::core_err)?;
        Ok(PyOrca { sim: OrcaSimulator::new(time_step, params) })
    }

    /// Add agents at positions (K, 2), m, with initial velocities (K, 2), m/s (zero when None).
    /// Returns their ids (consecutive, from the current number of agents).
    #[pyo3(signature = (positions, velocities = None))]
    fn add_agents(
        &mut self,
        positions: &Bound<'_, PyAny>,
        velocities: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<usize>> {
        let p = conv::vectors(positions, "positions", None)?;
        let v = match velocities {
            Some(v) if !v.is_none() => conv::vectors(v, "velocities", Some(p.len()))?,
            _ => vec![Vector::zeros(); p.len()],
        };
        Ok(p.iter().zip(&v).map(|(p, v)| self.sim.add_agent_with_velocity(*p, *v)).collect())
    }

    /// Add a solid polygon obstacle: vertices (K, 2), m, counter-clockwise (RVO2's
    /// convention), or two vertices for a two-sided segment. Returns the id of its first
    /// vertex. Clockwise vertices raise ParameterError (RVO2 would read them as a polygon whose
    /// outside is blocked: add_bounding_obstacle).
    fn add_obstacle(&mut self, vertices: &Bound<'_, PyAny>) -> PyResult<usize> {
        let v = conv::vectors(vertices, "vertices", None)?;
        if v.len() < 2 {
            return Err(errors::input(format!("`vertices` has {} rows, expected at least 2", v.len())));
        }
        self.sim.add_obstacle(&v).map_err(errors::core_err)
    }

    /// Add a bounding polygon: vertices (K ≥ 3, 2), m, clockwise; its outside is the obstacle
    /// (walls around the agents). Returns the id of its first vertex.
    fn add_bounding_obstacle(&mut self, vertices: &Bound<'_, PyAny>) -> PyResult<usize> {
        let v = conv::vectors(vertices, "vertices", None)?;
        self.sim.add_bounding_obstacle(&v).map_err(errors::core_err)
    }

    /// Build the obstacle tree now (RVO2's processObstacles). step() does this itself when
    /// obstacles were added since the last processing.
    fn process_obstacles(&mut self) {
        self.sim.process_obstacles();
    }

    /// Set every agent's preferred velocity: (N, 2), m/s, one row per agent.
    fn set_pref_velocities(&mut self, velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = conv::vectors(velocities, "velocities", Some(self.sim.agent_count()))?;
        for (i, v) in v.into_iter().enumerate() {
            self.sim.set_pref_velocity(i, v);
        }
        Ok(())
    }

    /// One simulation step (RVO2's doStep): new velocities for every agent, then every agent
    /// moves by velocity * time_step and the global time advances.
    fn step(&mut self, py: Python<'_>) -> PyResult<()> {
        let sim = &mut self.sim;
        py.detach(|| errors::guard(|| sim.step())).map_err(|p| errors::internal("Orca.step", p))
    }

    /// Agent positions, (N, 2), m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.sim.agent_count();
        conv::pairs_to_py(py, (0..n).map(|i| self.sim.position(i)).map(|p| [p.x, p.y]))
    }

    /// Agent velocities, (N, 2), m/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.sim.agent_count();
        conv::pairs_to_py(py, (0..n).map(|i| self.sim.velocity(i)).map(|p| [p.x, p.y]))
    }

    /// Agent preferred velocities, (N, 2), m/s.
    #[getter]
    fn pref_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.sim.agent_count();
        conv::pairs_to_py(py, (0..n).map(|i| self.sim.pref_velocity(i)).map(|p| [p.x, p.y]))
    }

    /// Simulated time, s (time_step times the number of steps).
    #[getter]
    fn global_time(&self) -> f64 {
        conv::tidy(self.sim.global_time())
    }

    /// The time step, s.
    #[getter]
    fn time_step(&self) -> f64 {
        conv::tidy(self.sim.time_step())
    }

    /// The number of agents.
    #[getter]
    fn num_agents(&self) -> usize {
        self.sim.agent_count()
    }

    fn __len__(&self) -> usize {
        self.sim.agent_count()
    }

    fn __repr__(&self) -> String {
        format!("<Orca: {} agents, t = {} s>", self.sim.agent_count(), self.sim.global_time())
    }
}
