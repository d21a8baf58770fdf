//! # sph-py
//!
//! The `sph_swarm` Python module: the controllers of [`sph_core`] (SPH with obstacle
//! detection, plain SPH, RVO, Bound), the ORCA simulator, and the simulator of `sph-sim`.
//!
//! The extension is the private `sph_swarm._sph_swarm`; `python/sph_swarm/__init__.py`
//! re-exports it and adds the pure-Python `sph_swarm.plot`. The Rust crates stay free of
//! Python types: every conversion is in [`conv`] (arrays and parameter values) and
//! [`params`] (keyword parameters), every error mapping in [`errors`].
//!
//! Build with maturin (`pip install ./crates/sph-py`); `cargo test -p sph-py` runs the Rust
//! unit tests.
#![forbid(unsafe_code)]
#![allow(clippy::std_instead_of_core, clippy::std_instead_of_alloc, clippy::alloc_instead_of_core)]

use pyo3::prelude::*;

pub mod controller;
pub mod conv;
pub mod errors;
pub mod orca;
pub mod params;
pub mod sim;

/// The crate (and Python package) version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The controller names make_controller accepts, in the order of the paper's Table I.
#[pyfunction]
fn controller_names() -> Vec<&'static str> {
    controller::controller_names()
}

/// The default parameters of a controller, by name, as a dict (what make_controller merges
/// keywords over).
#[pyfunction]
fn default_params<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    use sph_core::registry::ControllerParams;
    let kind = controller::parse_kind(name)?;
    match ControllerParams::defaults_for(kind) {
        ControllerParams::Sph(p) => {
            let p = if kind == sph_core::registry::ControllerKind::Sph { p.without_detection() } else { p };
            params::to_dict(py, &p)
        }
        ControllerParams::Rvo(p) => params::to_dict(py, &p),
        ControllerParams::Bound(p) => params::to_dict(py, &p),
    }
}

/// The private extension module `sph_swarm._sph_swarm`.
#[pymodule]
fn _sph_swarm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", VERSION)?;
    m.add("ROBOT_RADIUS", sph_sim::scenario::ROBOT_RADIUS as f64)?;
    errors::register(m)?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<controller::PySphController>()?;
    m.add_class::<controller::PyBound>()?;
    m.add_class::<controller::PyRvo>()?;
    m.add_function(wrap_pyfunction!(controller::make_controller, m)?)?;
    m.add_function(wrap_pyfunction!(controller_names, m)?)?;
    m.add_function(wrap_pyfunction!(default_params, m)?)?;
    m.add_class::<orca::PyOrca>()?;
    m.add_class::<sim::PyScenario>()?;
    m.add_class::<sim::PySimulation>()?;
    m.add_class::<sim::PyCommandedSimulation>()?;
    m.add_class::<sim::PyTrial>()?;
    m.add_class::<sim::PyTrials>()?;
    m.add_function(wrap_pyfunction!(sim::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(sim::scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_trials, m)?)?;
    Ok(())
}
