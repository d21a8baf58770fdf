//! Controllers by name: what the command line, the simulator, the toio bridge and the Python
//! module use to pick one.
//!
//! | name | controller |
//! |---|---|
//! | `sph-obs` | the paper's method with the project's defaults ([`SphParams::default`]) |
//! | `sph-obs-paper` | the same with every option at the paper's reading ([`SphParams::paper`]) |
//! | `sph` | plain SPH (Pac et al.): the same controller without detector and obstacle term |
//! | `rvo` | ORCA as RVO2 computes it, among the robots only ([`RvoController`]) |
//! | `rvo-assign` | the same ORCA under its own name for pattern formation: the swarm-interface recipe (ORCA among the robots plus an optimal robot–target assignment, which the caller makes and hands over as per-robot targets) |
//! | `bound` | contact-based bouncing ([`BoundController`]) |

use alloc::boxed::Box;
use alloc::string::ToString;
use core::fmt;
use core::str::FromStr;

use crate::bound::{BoundController, BoundParams};
use crate::controller::Controller;
use crate::error::CoreError;
use crate::rvo::{RvoController, RvoParams};
use crate::sph::{SphController, SphParams};

/// The controllers the project knows, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ControllerKind {
    /// `sph-obs`: the paper's method, project defaults.
    #[cfg_attr(feature = "serde", serde(rename = "sph-obs"))]
    SphObs,
    /// `sph-obs-paper`: the paper's method, every option at the paper's reading.
    #[cfg_attr(feature = "serde", serde(rename = "sph-obs-paper"))]
    SphObsPaper,
    /// `sph`: plain SPH without detector.
    #[cfg_attr(feature = "serde", serde(rename = "sph"))]
    Sph,
    /// `rvo`: ORCA among the robots.
    #[cfg_attr(feature = "serde", serde(rename = "rvo"))]
    Rvo,
    /// `bound`: contact-based bouncing.
    #[cfg_attr(feature = "serde", serde(rename = "bound"))]
    Bound,
    /// `rvo-assign`: ORCA among the robots, for per-robot targets from an assignment.
    #[cfg_attr(feature = "serde", serde(rename = "rvo-assign"))]
    RvoAssign,
}

impl ControllerKind {
    /// Every controller, in the order of the paper's Table I columns (ours first).
    pub const ALL: [ControllerKind; 5] = [
        ControllerKind::SphObs,
        ControllerKind::SphObsPaper,
        ControllerKind::Sph,
        ControllerKind::Rvo,
        ControllerKind::Bound,
    ];

    /// Every controller the registry builds: [`ControllerKind::ALL`], then `rvo-assign`.
    pub const EVERY: [ControllerKind; 6] = [
        ControllerKind::SphObs,
        ControllerKind::SphObsPaper,
        ControllerKind::Sph,
        ControllerKind::Rvo,
        ControllerKind::Bound,
        ControllerKind::RvoAssign,
    ];

    /// The controllers of a formation table: `rvo-assign` takes the place of `rvo` (the same
    /// ORCA; the assignment is the trial's, the same for every controller).
    pub const FORMATION: [ControllerKind; 5] = [
        ControllerKind::SphObs,
        ControllerKind::SphObsPaper,
        ControllerKind::Sph,
        ControllerKind::RvoAssign,
        ControllerKind::Bound,
    ];

    /// The name used on the command line and in results files.
    pub const fn name(self) -> &'static str {
        match self {
            ControllerKind::SphObs => "sph-obs",
            ControllerKind::SphObsPaper => "sph-obs-paper",
            ControllerKind::Sph => "sph",
            ControllerKind::Rvo => "rvo",
            ControllerKind::Bound => "bound",
            ControllerKind::RvoAssign => "rvo-assign",
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ControllerKind {
    type Err = CoreError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ControllerKind::EVERY
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| CoreError::UnknownController(s.to_string()))
    }
}

/// The parameters of any controller.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ControllerParams {
    /// For `sph-obs`, `sph-obs-paper` and `sph`.
    Sph(SphParams),
    /// For `rvo` and `rvo-assign`.
    Rvo(RvoParams),
    /// For `bound`.
    Bound(BoundParams),
}

impl ControllerParams {
    /// The default parameters of a controller.
    pub fn defaults_for(kind: ControllerKind) -> Self {
        match kind {
            ControllerKind::SphObs => ControllerParams::Sph(SphParams::default()),
            ControllerKind::SphObsPaper => ControllerParams::Sph(SphParams::paper()),
            ControllerKind::Sph => ControllerParams::Sph(SphParams::default().without_detection()),
            ControllerKind::Rvo | ControllerKind::RvoAssign => ControllerParams::Rvo(RvoParams::default()),
            ControllerKind::Bound => ControllerParams::Bound(BoundParams::default()),
        }
    }

    /// Validate, naming the offending field.
    pub fn validate(&self) -> Result<(), CoreError> {
        match self {
            ControllerParams::Sph(p) => p.validate(),
            ControllerParams::Rvo(p) => p.validate(),
            ControllerParams::Bound(p) => p.validate(),
        }
    }
}

/// Build a controller of `kind` for `n_robots` robots. `seed` feeds any randomness the
/// controller has (Bound's bounces); the others ignore it.
///
/// # Errors
/// Parameters of the wrong kind for `kind`, or invalid parameters.
pub fn build_controller(
    kind: ControllerKind,
    params: &ControllerParams,
    n_robots: usize,
    seed: u64,
) -> Result<Box<dyn Controller>, CoreError> {
    Ok(match (kind, params) {
        (ControllerKind::SphObs, ControllerParams::Sph(p)) => {
            Box::new(SphController::with_name(*p, n_robots, "sph-obs")?)
        }
        (ControllerKind::SphObsPaper, ControllerParams::Sph(p)) => {
            Box::new(SphController::with_name(*p, n_robots, "sph-obs-paper")?)
        }
        (ControllerKind::Sph, ControllerParams::Sph(p)) => {
            // `sph` is by definition the controller without detector and obstacle term.
            Box::new(SphController::with_name(p.without_detection(), n_robots, "sph")?)
        }
        (ControllerKind::Rvo, ControllerParams::Rvo(p)) => Box::new(RvoController::new(*p, n_robots)?),
        (ControllerKind::RvoAssign, ControllerParams::Rvo(p)) => {
            Box::new(RvoController::with_name(*p, n_robots, "rvo-assign")?)
        }
        (ControllerKind::Bound, ControllerParams::Bound(p)) => {
            Box::new(BoundController::new(*p, n_robots, seed)?)
        }
        _ => return Err(CoreError::ParamsMismatch { controller: kind.name() }),
    })
}

/// [`build_controller`] with the controller's default parameters.
pub fn build_default(
    kind: ControllerKind,
    n_robots: usize,
    seed: u64,
) -> Result<Box<dyn Controller>, CoreError> {
    build_controller(kind, &ControllerParams::defaults_for(kind), n_robots, seed)
}
