//! # sph-core
//!
//! The controllers of sph-swarm, free of I/O and of `std`: the SPH swarm controller with
//! indirect obstacle detection (Eguchi et al., IROS 2024), its baselines, and the
//! effective-centre differential-drive model they share.
//!
//! The crate is `#![no_std]` with `alloc`; the optional `std` feature only links std. It builds
//! for bare-metal targets such as `thumbv7em-none-eabihf` with
//! `--no-default-features --features libm`.
//!
//! ## Where things live
//! - [`math`]: the one scalar type [`Real`](math::Real) and the vector aliases.
//! - [`kernel`]: the Gaussian SPH kernel (paper eq. 1) and its gradient.
//! - [`kinematics`]: the effective-centre conversion (eq. 15) and wheel saturation.
//! - [`sph`]: the SPH controller (eq. 1–14), its parameters and options.
//! - [`detector`]: the indirect collision detector (eq. 11–12) and the shared point memory.
//! - [`controller`]: the [`Controller`](controller::Controller) trait every controller implements.
//! - [`isa`]: the instruction-set level the SPH step runs on (AVX2, AVX-512 when present).
//! - [`bound`], [`rvo`]: the baselines (Bound, and RVO2's ORCA as a controller); [`orca`]: the
//!   ORCA simulator ported from RVO2 that [`rvo`] drives.
//! - [`latency`]: latency compensation around any controller.
//! - [`registry`]: every controller by name, with its parameters.
//! - [`rng`]: the portable seeded generator; [`error`]: the one error type.
//! - [`prelude`]: the common items in one glob import.
//!
//! ## Example
//! ```
//! use sph_core::prelude::*;
//!
//! let params = SphParams::default();
//! let mut ctrl = SphController::new(params, 3).expect("valid parameters");
//! let robots = [
//!     RobotObservation::new(Vector::new(0.10, 0.40), 0.0),
//!     RobotObservation::new(Vector::new(0.15, 0.45), 1.0),
//!     RobotObservation::new(Vector::new(0.10, 0.50), -1.0),
//! ];
//! let mut out = [Command::default(); 3];
//! ctrl.step(&Observation::new(&robots, Targets::Single(Vector::new(0.75, 0.45))), &mut out)
//!     .expect("finite input");
//! assert!(out.iter().all(|c| c.velocity.norm() <= ctrl.params().v_max + 1e-6));
//! ```
#![no_std]
#![warn(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::std_instead_of_alloc, clippy::alloc_instead_of_core)]

// The float routines (sqrt, sin_cos, exp, powf, ...) come from nalgebra's std or libm support;
// with neither, nalgebra implements no float math for f32 and nothing here would compile.
#[cfg(not(any(feature = "std", feature = "libm", feature = "deterministic")))]
compile_error!(
    "sph-core needs float math: enable the `std` feature (the default) or, on no_std targets, \
     `libm` (e.g. `--no-default-features --features libm`)"
);

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

/// The exact nalgebra this crate uses, so dependants name the same version.
pub use nalgebra as na;

// The public API: each module is a namespace users need, and each public type has one path,
// `sph_core::<module>::<Type>`, plus the `prelude` for a glob import.
pub mod bound;
pub mod controller;
pub mod detector;
pub mod error;
pub mod isa;
pub mod kernel;
pub mod kinematics;
pub mod latency;
pub mod link_rule;
pub mod math;
pub mod metrics;
pub mod orca;
pub mod registry;
pub mod rng;
pub mod rvo;
pub mod sph;

// Internals: the robots' and points' cell grid of the SPH step.
mod grid;

/// The examples of the workspace README, compiled and run as doctests.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Everything a typical user of the controllers needs, in one import: the controller trait and
/// its input and output types, the scalar and vector types, the error, and every controller
/// with its parameters. Each item here is a re-export of its canonical path (its module).
pub mod prelude {
    pub use crate::bound::{BoundController, BoundParams};
    pub use crate::controller::{
        Command, Contact, Controller, Observation, RobotObservation, Targets, Workspace,
    };
    pub use crate::error::CoreError;
    pub use crate::kinematics::{DiffDrive, WheelSpeeds};
    pub use crate::latency::{LatencyCompensated, LatencyParams};
    pub use crate::math::{Real, Vector};
    pub use crate::rvo::{RvoController, RvoParams};
    pub use crate::sph::{SphController, SphOptions, SphParams};
}
