//! Choosing and building controllers: the registry of sph-core plus the per-scenario
//! parameter overrides.

use serde::Serialize;
use sph_core::Controller;
use sph_core::registry::{ControllerKind, ControllerParams, build_controller};

use crate::error::SimError;
use crate::scenario::{Scenario, merge_overrides};

/// Something that builds a fresh controller for each trial.
///
/// The simulator uses [`ControllerSpec`]; tests may supply their own controllers.
pub trait ControllerFactory: Sync {
    /// The controller's name in results (`sph-obs`, …).
    fn label(&self) -> String;
    /// A fresh controller for `n_robots` robots; `seed` feeds its randomness.
    ///
    /// # Errors
    /// Invalid parameters.
    fn build(&self, n_robots: usize, seed: u64) -> Result<Box<dyn Controller>, SimError>;
    /// The parameters, for the results file's `config`.
    fn params_json(&self) -> serde_json::Value;
}

/// A registry controller with resolved parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControllerSpec {
    /// Which controller.
    pub kind: ControllerKind,
    /// Its parameters (defaults merged with any scenario overrides).
    pub params: ControllerParams,
}

impl ControllerSpec {
    /// The controller's defaults, with the scenario's `[controllers.<name>]` table merged over
    /// them when present.
    ///
    /// # Errors
    /// [`SimError::Scenario`] naming the offending override key.
    pub fn for_scenario(kind: ControllerKind, scenario: &Scenario, origin: &str) -> Result<Self, SimError> {
        let params = resolve_params(kind, scenario.controller_overrides(kind.name()))
            .map_err(|m| SimError::scenario(origin, format!("controllers.{}", kind.name()), m))?;
        Ok(ControllerSpec { kind, params })
    }
}

impl ControllerFactory for ControllerSpec {
    fn label(&self) -> String {
        self.kind.name().to_owned()
    }
    fn build(&self, n_robots: usize, seed: u64) -> Result<Box<dyn Controller>, SimError> {
        build_controller(self.kind, &self.params, n_robots, seed)
            .map_err(|source| SimError::Controller { controller: self.kind.name().to_owned(), source })
    }
    fn params_json(&self) -> serde_json::Value {
        serde_json::to_value(self.params).unwrap_or(serde_json::Value::Null)
    }
}

/// `kind`'s default parameters with `overrides` merged over them (unknown keys rejected),
/// then validated.
///
/// # Errors
/// A message naming the key and what was expected.
pub fn resolve_params(
    kind: ControllerKind,
    overrides: Option<&toml::Table>,
) -> Result<ControllerParams, String> {
    let defaults = ControllerParams::defaults_for(kind);
    let params = match overrides {
        None => defaults,
        Some(t) => match defaults {
            ControllerParams::Sph(p) => ControllerParams::Sph(merge_overrides(&p, t)?),
            ControllerParams::Rvo(p) => ControllerParams::Rvo(merge_overrides(&p, t)?),
            ControllerParams::Bound(p) => ControllerParams::Bound(merge_overrides(&p, t)?),
        },
    };
    params.validate().map_err(|e| e.to_string())?;
    Ok(params)
}
