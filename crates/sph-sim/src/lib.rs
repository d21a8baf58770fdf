//! # sph-sim
//!
//! A Rapier2d simulator of toio swarms driven by the controllers of [`sph_core`]: scenario
//! files, the differential-drive robot model, contact ground truth, Monte-Carlo trials with
//! the paper's protocol, metrics, checkpointed batch runs and plots.
//!
//! - [`scenario`]: the TOML scenario schema, validation and the built-in fields.
//! - [`overrides`]: merging override tables and keyword parameters over defaults.
//! - [`fieldgen`]: generated fields (five families), the solvability search, shortest paths.
//! - [`formation`]: pattern formation: shapes, the robot–target assignment, the formation metrics.
//! - [`profile`]: the `ideal` and `toio` robot profiles.
//! - [`robot`]: latency, quantisation and first-order motor lag per substep.
//! - [`world`]: the Rapier world, the drive model and contact queries.
//! - [`trial`]: one trial and its [`TrialRecord`].
//! - [`batch`]: parallel, checkpointed batches of trials and their summary rows.
//! - [`suite`]: every field file of a directory × controllers: Wilson intervals, time
//!   ratios, failures by cause.
//! - [`controllers`]: building registry controllers with scenario overrides.
//! - [`plot`]: Fig. 4 (trajectories) and Fig. 6 (scaling) as SVG or PNG.
//! - [`replay`]: the replay page, one self-contained HTML file that plays a trial back.
//! - [`plot_formation`]: the formation plot (targets, matched pairs, inferred points).
//! - [`plot_suite`]: the suite's reachability by family with Wilson intervals.
//! - [`plot_goal`]: the fraction of robots in the goal against time (large swarms).
//! - [`bench`](mod@bench): the Fig. 6 controller-step timing.
//! - [`paper`]: the paper's Table I/II numbers.
//! - [`realtime`]: the simulator's real-time factor on a field.
//! - [`convert`]: the only glam ↔ nalgebra conversions.
//! - `toio` (feature `toio`): virtual toio cubes at the byte level for sph-toio's bridge.
//!
//! ## Example
//! ```
//! use sph_core::registry::ControllerKind;
//! use sph_sim::{ControllerFactory, ControllerSpec, RobotProfile, Scenario, TrialOptions};
//!
//! let mut field = Scenario::builtin("barricade")?;
//! field.time_limit = 2.0; // a short look; the paper's limit is 100 s
//! let spec = ControllerSpec::for_scenario(ControllerKind::Bound, &field, "barricade")?;
//! let mut controller = spec.build(field.robots.count, 7)?;
//! let opts = TrialOptions { profile: RobotProfile::IDEAL, seed: 7, record_trajectory: true };
//! let record = sph_sim::run_trial(&field, controller.as_mut(), &opts)?;
//! assert!(record.valid && !record.success);
//! assert_eq!(record.trajectory.map(|t| t.len()), Some(21)); // start + 20 cycles of 0.1 s
//! # Ok::<(), sph_sim::SimError>(())
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// The workspace's `std_instead_of_*` lints guard sph-core's no_std build; this crate is std
// only (Rapier, files, threads), where naming `std` is the plain choice.
#![allow(clippy::std_instead_of_core, clippy::std_instead_of_alloc, clippy::alloc_instead_of_core)]

pub mod batch;
pub mod bench;
pub mod controllers;
pub mod convert;
pub mod error;
pub mod fieldgen;
pub mod formation;
pub mod limits;
pub mod paper;
pub mod plot;
pub mod plot_formation;
pub mod plot_goal;
pub mod plot_suite;
pub mod profile;
pub mod realtime;
pub mod replay;
pub mod robot;
pub mod scenario;
pub mod suite;
#[cfg(feature = "toio")]
pub mod toio;
pub mod trial;
pub mod world;

pub use batch::{
    BatchJob, BatchOptions, BatchResults, Checkpoint, CheckpointSummary, TableRow, checkpoint_config,
    inspect_checkpoint, run_batch, run_batch_observed, write_atomic,
};
pub use controllers::{ControllerFactory, ControllerSpec, DetectorTolerance};
pub use error::SimError;
pub use profile::{ProfileName, RobotProfile};
pub use scenario::{Obstacle, Scenario, overrides};
pub use trial::{StepOutcome, Trial, TrialOptions, TrialRecord, run_trial};
pub use world::World;

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
