//! The controllers: one base class holding any registry controller, and a subclass per family
//! whose constructor takes that family's parameters as keywords.

use numpy::PyArray2;
use std::sync::{Mutex, MutexGuard};

use pyo3::prelude::*;
use pyo3::types::PyDict;
use sph_core::bound::BoundParams;
use sph_core::controller::{Command, Contact, Controller, Observation, RobotObservation, Targets, Workspace};
use sph_core::math::Vector;
use sph_core::registry::{ControllerKind, ControllerParams, build_controller};
use sph_core::rvo::RvoParams;
use sph_core::sph::SphParams;

use crate::{conv, errors, params};

/// What `Controller.step` returns: (velocities, wheel_speeds).
type StepResult<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// The goal(s) of a controller.
#[derive(Debug, Clone)]
pub enum Goal {
    /// One goal for every robot.
    Single(Vector),
    /// One goal per robot.
    PerRobot(Vec<Vector>),
}

impl Goal {
    /// A `(2,)` point or an `(n, 2)` array of per-robot goals.
    pub fn from_py(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Goal> {
        Ok(match conv::point_or_points(obj, "goal", n)? {
            conv::OneOrMany::One(g) => Goal::Single(g),
            conv::OneOrMany::Many(g) => Goal::PerRobot(g),
        })
    }

    fn targets(&self) -> Targets<'_> {
        match self {
            Goal::Single(g) => Targets::Single(*g),
            Goal::PerRobot(g) => Targets::PerRobot(g),
        }
    }
}

/// A swarm controller: measured poses in, one command per robot out, once per control cycle.
///
/// Not constructed directly: use SphController, Bound, Rvo or make_controller.
#[pyclass(name = "Controller", module = "sph_swarm", subclass)]
pub struct PyController {
    // A Mutex only to make the class Sync (pyclasses must be); `&mut self` methods use
    // `get_mut`, which does not lock.
    inner: Mutex<Box<dyn Controller>>,
    kind: ControllerKind,
    params: ControllerParams,
    goal: Goal,
    robots: Vec<RobotObservation>,
    out: Vec<Command>,
    contacts: Vec<Option<Contact>>,
}

impl PyController {
    /// Build `kind` with `params` for `n` robots heading for `goal`.
    pub fn build(
        kind: ControllerKind,
        params: ControllerParams,
        n: usize,
        goal: Goal,
        seed: u64,
    ) -> PyResult<Self> {
        let inner = build_controller(kind, &params, n, seed).map_err(errors::core_err)?;
        // `sph` switches the detector off whatever the parameters say: report what runs.
        let params = match (kind, params) {
            (ControllerKind::Sph, ControllerParams::Sph(p)) => ControllerParams::Sph(p.without_detection()),
            (_, p) => p,
        };
        Ok(PyController {
            inner: Mutex::new(inner),
            kind,
            params,
            goal,
            robots: vec![RobotObservation::default(); n],
            out: vec![Command::default(); n],
            contacts: vec![None; n],
        })
    }

    /// The Rust controller, locked.
    pub fn lock(&self) -> MutexGuard<'_, Box<dyn Controller>> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The Rust controller, mutably.
    pub fn inner_mut(&mut self) -> &mut Box<dyn Controller> {
        self.inner.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    /// The number of robots it drives.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// The goal(s) it was built with.
    pub fn goal(&self) -> &Goal {
        &self.goal
    }

    /// Its registry kind.
    pub fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// Its parameters.
    pub fn controller_params(&self) -> &ControllerParams {
        &self.params
    }

    fn read_contacts(&mut self, obj: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.robots.len();
        self.contacts.iter_mut().for_each(|c| *c = None);
        let a = conv::rows(obj, "contacts", 5)?;
        for (row, r) in a.chunks_exact(5).enumerate() {
            let idx = r[0];
            if idx.fract() != 0.0 || idx < 0.0 || idx >= n as f64 {
                return Err(errors::input(format!(
                    "`contacts` row {row}: robot index {idx} is not an integer in [0, {n})"
                )));
            }
            let i = idx as usize;
            if self.contacts[i].is_some() {
                return Err(errors::input(format!("`contacts` row {row}: robot {i} has two contacts")));
            }
            self.contacts[i] = Some(Contact {
                point: Vector::new(r[1] as f32, r[2] as f32),
                normal: Vector::new(r[3] as f32, r[4] as f32),
            });
        }
        Ok(())
    }
}

#[pymethods]
impl PyController {
    /// Compute one control cycle.
    ///
    /// positions: (N, 2) measured body centres, m. headings: (N,) headings, rad.
    /// contacts: for controllers that read a contact sensor (Bound with contacts="sensor"):
    /// an (M, 5) array, one row per robot in contact, [robot index, point x, point y, normal x,
    /// normal y] (normal from the obstacle towards the robot, any length), or None for no
    /// contact. Other controllers reject it. active: optional (N,) bool mask; inactive robots get
    /// a zero command and take no part. workspace: optional [x_min, y_min, x_max, y_max], m,
    /// the area the robots are localised in (a mat); sph-obs's routing treats the rest as
    /// closed.
    ///
    /// Returns (velocities, wheel_speeds): (N, 2) effective-centre velocities, m/s, and
    /// (N, 2) [left, right] wheel speeds, m/s. requested=True returns, instead of the
    /// velocities the wheels achieve, the velocities the controller asked for before the
    /// drive's saturation (the action of sph_swarm.envs, which converts them the same way).
    #[pyo3(signature = (positions, headings, *, contacts = None, active = None, requested = false, workspace = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        positions: &Bound<'py, PyAny>,
        headings: &Bound<'py, PyAny>,
        contacts: Option<&Bound<'py, PyAny>>,
        active: Option<&Bound<'py, PyAny>>,
        requested: bool,
        workspace: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<StepResult<'py>> {
        let n = self.robots.len();
        conv::read_poses(positions, headings, n, &mut self.robots)?;
        let use_contacts = match contacts {
            Some(c) if !c.is_none() => {
                if !self.inner_mut().uses_contacts() {
                    return Err(errors::input(format!(
                        "`contacts`: controller `{}` does not read a contact sensor (only Bound with \
                         contacts=\"sensor\" does)",
                        self.inner_mut().name()
                    )));
                }
                self.read_contacts(c)?;
                true
            }
            _ => false,
        };
        let mask = match active {
            Some(a) if !a.is_none() => Some(conv::mask(a, "active", n)?),
            _ => None,
        };
        let area = match workspace {
            Some(w) if !w.is_none() => {
                let c = conv::scalars(w, "workspace", Some(4))?;
                let area = Workspace::new(Vector::new(c[0], c[1]), Vector::new(c[2], c[3]));
                area.validate().map_err(|e| errors::input(format!("`workspace`: {e}")))?;
                Some(area)
            }
            _ => None,
        };
        let PyController { inner, goal, robots, out, contacts, .. } = self;
        let inner = inner.get_mut().unwrap_or_else(|e| e.into_inner());
        let result = py.detach(|| {
            errors::guard(|| {
                let mut obs = Observation::new(robots, goal.targets());
                if use_contacts {
                    obs = obs.with_contacts(contacts);
                }
                if let Some(m) = &mask {
                    obs = obs.with_active(m);
                }
                if let Some(w) = area {
                    obs = obs.with_workspace(w);
                }
                inner.step(&obs, out)
            })
        });
        match result {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(errors::core_err(e)),
            Err(panic) => return Err(errors::internal("Controller.step", panic)),
        }
        let v = if requested {
            conv::pairs_to_py(py, self.out.iter().map(|c| [c.requested.x, c.requested.y]))?
        } else {
            conv::pairs_to_py(py, self.out.iter().map(|c| [c.velocity.x, c.velocity.y]))?
        };
        let w = conv::pairs_to_py(py, self.out.iter().map(|c| [c.wheels.left, c.wheels.right]))?;
        Ok((v, w))
    }

    /// Forget all state (velocity state, detector integrals, collision points, random
    /// stream), as if newly constructed.
    fn reset(&mut self) {
        self.inner_mut().reset();
    }

    /// The controller's name as the command line knows it ("sph-obs", "bound", ...).
    #[getter]
    fn name(&self) -> &'static str {
        self.lock().name()
    }

    /// The number of robots.
    #[getter]
    fn n_robots(&self) -> usize {
        self.lock().robot_count()
    }

    /// The control period, s.
    #[getter]
    fn period(&self) -> f64 {
        conv::tidy(self.lock().period())
    }

    /// Whether step() reads `contacts` (a contact sensor).
    #[getter]
    fn uses_contacts(&self) -> bool {
        self.lock().uses_contacts()
    }

    /// The parameters as a dict (nested dicts for sub-structures), as serde serializes them.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.params {
            ControllerParams::Sph(p) => params::to_dict(py, p),
            ControllerParams::Rvo(p) => params::to_dict(py, p),
            ControllerParams::Bound(p) => params::to_dict(py, p),
        }
    }

    /// The obstacle points inferred so far, (M, 2), m (empty for controllers without a
    /// detector).
    #[getter]
    fn collision_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        conv::vectors_to_py(py, self.lock().collision_points())
    }

    /// The goal: a (2,) array for one goal, or (N, 2) per-robot goals, m. Settable.
    #[getter]
    fn get_goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(match &self.goal {
            Goal::Single(g) => numpy::PyArray1::from_vec(py, vec![g.x as f64, g.y as f64]).into_any(),
            Goal::PerRobot(g) => conv::vectors_to_py(py, g)?.into_any(),
        })
    }

    #[setter]
    fn set_goal(&mut self, goal: &Bound<'_, PyAny>) -> PyResult<()> {
        self.goal = Goal::from_py(goal, self.robots.len())?;
        Ok(())
    }

    fn __repr__(&self) -> String {
        let c = self.lock();
        format!("<{} controller for {} robots>", c.name(), c.robot_count())
    }
}

fn count(n_robots: &Bound<'_, PyAny>) -> PyResult<usize> {
    let n = conv::non_negative(n_robots, "n_robots")?;
    let max = sph_sim::limits::MAX_ROBOTS;
    usize::try_from(n).ok().filter(|&n| n <= max).ok_or_else(|| {
        errors::parameter(
            Some("n_robots"),
            format!("`n_robots` = {n}: expected at most {max} robots (the memory limit sph_sim::limits::MAX_ROBOTS)"),
        )
    })
}

/// The SPH controller; with obstacle detection on (the default), the paper's method.
///
/// SphController(n_robots, goal, *, obstacle_detection=True, **params). Every field of the
/// Rust SphParams is a keyword; nested structures (detector, memory, options, drive) take a
/// dict merged over the defaults, e.g. detector={"zeta": 0.2}, or flat dotted names,
/// **{"detector.zeta": 0.2}. obstacle_detection sets detector.enabled (name "sph-obs" when
/// on, "sph" when off); a detector.enabled keyword must agree with it. Unknown or invalid
/// values raise ParameterError (a ValueError) naming the dotted key.
#[pyclass(name = "SphController", module = "sph_swarm", extends = PyController)]
pub struct PySphController;

#[pymethods]
impl PySphController {
    #[new]
    #[pyo3(signature = (n_robots, goal, *, obstacle_detection = true, **params))]
    fn new(
        n_robots: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        obstacle_detection: bool,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = count(n_robots)?;
        let goal = Goal::from_py(goal, n)?;
        let mut defaults = SphParams::default();
        defaults.detector.enabled = obstacle_detection;
        let p: SphParams = params::with_kwargs(&defaults, params)?;
        if p.detector.enabled != obstacle_detection {
            return Err(errors::parameter(
                Some("detector.enabled"),
                format!(
                    "invalid parameter `detector.enabled` = {}: contradicts obstacle_detection={}; \
                     set obstacle_detection instead",
                    if p.detector.enabled { "True" } else { "False" },
                    if obstacle_detection { "True" } else { "False" },
                ),
            ));
        }
        let kind = if obstacle_detection { ControllerKind::SphObs } else { ControllerKind::Sph };
        let base = PyController::build(kind, ControllerParams::Sph(p), n, goal, 0)?;
        Ok(PyClassInitializer::from(base).add_subclass(PySphController))
    }
}

/// The contact-based Bound baseline: seek the goal, bounce off contacts in a random direction.
///
/// Bound(n_robots, goal, *, seed=0, **params): seed draws the random bounce angles; the
/// keywords are the fields of the Rust BoundParams (contacts="sensor" reads step(contacts=...),
/// contacts="detector" uses the speed-gap detector instead).
#[pyclass(name = "Bound", module = "sph_swarm", extends = PyController)]
pub struct PyBound;

#[pymethods]
impl PyBound {
    #[new]
    #[pyo3(signature = (n_robots, goal, *, seed = conv::Seed(0), **params))]
    #[pyo3(text_signature = "(n_robots, goal, *, seed=0, **params)")]
    fn new(
        n_robots: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        seed: conv::Seed,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = count(n_robots)?;
        let goal = Goal::from_py(goal, n)?;
        let p: BoundParams = params::with_kwargs(&BoundParams::default(), params)?;
        let base = PyController::build(ControllerKind::Bound, ControllerParams::Bound(p), n, goal, seed.0)?;
        Ok(PyClassInitializer::from(base).add_subclass(PyBound))
    }
}

/// The ORCA baseline (RVO2's algorithm among the robots only; it does not see obstacles).
///
/// Rvo(n_robots, goal, **params): the keywords are the fields of the Rust RvoParams.
#[pyclass(name = "Rvo", module = "sph_swarm", extends = PyController)]
pub struct PyRvo;

#[pymethods]
impl PyRvo {
    #[new]
    #[pyo3(signature = (n_robots, goal, **params))]
    fn new(
        n_robots: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = count(n_robots)?;
        let goal = Goal::from_py(goal, n)?;
        let p: RvoParams = params::with_kwargs(&RvoParams::default(), params)?;
        let base = PyController::build(ControllerKind::Rvo, ControllerParams::Rvo(p), n, goal, 0)?;
        Ok(PyClassInitializer::from(base).add_subclass(PyRvo))
    }
}

/// The names make_controller accepts, in the order of the paper's Table I.
pub fn controller_names() -> Vec<&'static str> {
    ControllerKind::ALL.iter().map(|k| k.name()).collect()
}

/// Parse a controller name; an unknown one raises ParameterError listing the valid names.
pub fn parse_kind(name: &str) -> PyResult<ControllerKind> {
    name.parse::<ControllerKind>().map_err(|_| {
        errors::parameter(
            Some("name"),
            format!("unknown controller `{name}`: expected one of {}", controller_names().join(", ")),
        )
    })
}

/// The defaults of `kind` with `kwargs` merged over them.
pub fn kind_params(kind: ControllerKind, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<ControllerParams> {
    Ok(match ControllerParams::defaults_for(kind) {
        ControllerParams::Sph(p) => ControllerParams::Sph(params::with_kwargs(&p, kwargs)?),
        ControllerParams::Rvo(p) => ControllerParams::Rvo(params::with_kwargs(&p, kwargs)?),
        ControllerParams::Bound(p) => ControllerParams::Bound(params::with_kwargs(&p, kwargs)?),
    })
}

/// Build any controller the command line knows by name: "sph-obs", "sph-obs-paper", "sph",
/// "rvo" or "bound".
///
/// The keywords are that controller's parameters (as for SphController, Rvo and Bound),
/// merged over its defaults; seed feeds Bound's random bounces (the others ignore it). Returns
/// a SphController, Rvo or Bound instance. An unknown name raises ParameterError (a
/// ValueError) listing the valid names.
#[pyfunction]
#[pyo3(signature = (name, n_robots, goal, *, seed = conv::Seed(0), **params))]
#[pyo3(text_signature = "(name, n_robots, goal, *, seed=0, **params)")]
pub fn make_controller(
    py: Python<'_>,
    name: &str,
    n_robots: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    seed: conv::Seed,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let kind = parse_kind(name)?;
    let n = count(n_robots)?;
    let goal = Goal::from_py(goal, n)?;
    let p = kind_params(kind, params)?;
    let base = PyController::build(kind, p, n, goal, seed.0)?;
    let init = PyClassInitializer::from(base);
    Ok(match kind {
        ControllerKind::SphObs | ControllerKind::SphObsPaper | ControllerKind::Sph => {
            Py::new(py, init.add_subclass(PySphController))?.into_any()
        }
        ControllerKind::Rvo | ControllerKind::RvoAssign => Py::new(py, init.add_subclass(PyRvo))?.into_any(),
        ControllerKind::Bound => Py::new(py, init.add_subclass(PyBound))?.into_any(),
    })
}
