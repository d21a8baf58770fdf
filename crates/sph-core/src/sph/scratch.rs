//! The per-step arrays of the SPH step, in cell (slot) order, and the neighbour record the pair
//! passes read (kept per band by `passes.rs`).
//!
//! A *slot* is a robot's place in the cell order of this step (`Scratch::slot_of` maps robot
//! index to slot). Every array here is kept between steps, so a warm step allocates nothing.

use alloc::vec::Vec;

use crate::math::Real;

/// [`Slot`] field: x of the effective centre, m.
pub(super) const POS_X: usize = 0;
/// [`Slot`] field: y of the effective centre, m.
pub(super) const POS_Y: usize = 1;
/// [`Slot`] field: x of the velocity state v_i, m/s.
pub(super) const VEL_X: usize = 2;
/// [`Slot`] field: y of the velocity state v_i, m/s.
pub(super) const VEL_Y: usize = 3;
/// [`Slot`] field: m/ρ_i, m² (the SPH volume of the particle).
pub(super) const MASS_OVER_DENSITY: usize = 4;
/// [`Slot`] field: σ_xx/ρ_i² (stress over density squared, eq. 3), m⁴/s² per mass unit.
pub(super) const STRESS_XX: usize = 5;
/// [`Slot`] field: σ_xy/ρ_i², as [`STRESS_XX`].
pub(super) const STRESS_XY: usize = 6;
/// [`Slot`] field: σ_yy/ρ_i², as [`STRESS_XX`].
pub(super) const STRESS_YY: usize = 7;

/// What the pair passes read of a neighbour, in one 32-byte record so that a neighbour costs
/// one cache line: position and velocity (written when the robots are sorted), m/ρ (after
/// the density pass) and σ/ρ² (after the stress pass). Indexed by [`POS_X`] … [`STRESS_YY`].
pub(super) type Slot = [Real; 8];

/// Per-step scratch arrays, in slot order unless a field says otherwise.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    /// x of each slot's effective centre, m: the positions again as plain arrays, for the
    /// contiguous candidate scan of the density pass.
    pub(super) pos_x: Vec<Real>,
    /// y of each slot's effective centre, m (see `pos_x`).
    pub(super) pos_y: Vec<Real>,
    /// The pair passes' bands of whole cell rows, with their arrays and neighbour lists.
    pub(super) bands: super::passes::Bands,
    /// The active robots in index order (the slot order of `NeighborSearch::AllPairs`).
    pub(super) active: Vec<u32>,
    /// The slot of each robot, in robot order (`u32::MAX` if inactive).
    pub(super) slot_of: Vec<u32>,
    /// x of each collision point, m, in the order the obstacle term scans them (point-grid
    /// order, or memory order below the grid threshold).
    pub(super) point_x: Vec<Real>,
    /// y of each collision point, m (see `point_x`).
    pub(super) point_y: Vec<Real>,
    /// ‖q_ref − q_i‖ of each slot, m (`SphController::goal_distance` in slot order; gathered by
    /// the point-side obstacle pass only).
    pub(super) goal_distance: Vec<Real>,
    /// x of each slot's f_obs sum (eq. 13) before the gain K_obs, m⁻³, from the point-side
    /// pass (`SphController::obstacle_pass`).
    pub(super) obstacle_x: Vec<Real>,
    /// y of each slot's f_obs sum before K_obs (see `obstacle_x`).
    pub(super) obstacle_y: Vec<Real>,
    /// The parallel step's candidate ranges of each collision point in the robots' grid.
    #[cfg(feature = "parallel")]
    pub(super) point_ranges: Vec<[(u32, u32); 3]>,
}
