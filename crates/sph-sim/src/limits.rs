//! The size limits every entry point checks before it allocates (docs/reliability.md).
//!
//! A run's memory grows with its robots, obstacles and trials; without a bound a typo
//! (`robots.count = 1000000000`) ends in an out-of-memory abort instead of an error. Each
//! limit is a constant here, named by the error that enforces it; to raise one, change it
//! here and rebuild (docs/reliability.md gives the memory each one stands for).

use sph_core::math::Real;

/// Most robots of one scenario, controller or benchmark swarm: 10⁶. At about 1 KiB per
/// robot (Rapier body and collider, controller scratch, trial record), 10⁶ robots need about
/// 1 GiB, within a workstation's memory; `bench --robots 1000000` fits.
pub const MAX_ROBOTS: usize = 1_000_000;

/// Most obstacles of one scenario: 10⁵. Each becomes at least one fixed Rapier collider
/// (about 1 KiB with its broad-phase entry); the generated fields have fewer than 10³.
pub const MAX_OBSTACLES: usize = 100_000;

/// Most vertices of one polygon or chain obstacle: 10⁴.
pub const MAX_POINTS_PER_OBSTACLE: usize = 10_000;

/// Most trials of one batch (jobs × trials): 10⁶. Every trial's record (about 300 bytes
/// without trajectories) is kept until the results are written.
pub const MAX_TRIALS: usize = 1_000_000;

/// Longest simulated time of one trial, s: one day (864,000 control cycles). A trial that
/// cannot reach its goal runs to its time limit, so the bound keeps every run finite.
pub const MAX_TIME_LIMIT_S: Real = 86_400.0;
