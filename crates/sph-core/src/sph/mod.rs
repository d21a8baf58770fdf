//! The SPH swarm controller with indirect obstacle detection (paper eq. 1–14).
//!
//! Each robot is an SPH particle at its effective centre `q_i` with a velocity state `v_i`.
//! Per control cycle (Δt):
//!
//! ```text
//! ρ_i   = Σ_j m W(R_ij)                                                  (eq. 2)
//! p_i   = K ρ0 [(ρ_i/ρ0)^γ − 1]                                           (eq. 5)
//! L_i   = Σ_j (m/ρ_j) (v_j − v_i) ⊗ ∇_i W_ij          (velocity gradient, E3)
//! σ_i   = −p_i I + μ (L + Lᵀ − f tr(L) I)        (eq. 4, f = 2/3 in the paper)
//! f_sph = Σ_j m (σ_i/ρ_i² + σ_j/ρ_j²) ∇_i W_ij                              (eq. 3)
//! f_rep = K_rep Σ_j (q_i − q_j)/‖q_i − q_j‖² W(R_ij)                        (eq. 6)
//! f_pos = K_p (q_ref − q_i) − K_d v_i                                (eq. 7, sign fixed)
//! f_obs = K_obs Σ_k (q_i − c_k)/‖q_i − c_k‖² W(‖q_i − c_k‖/h)              (eq. 13)
//! v_i  ← sat_{V_max}(v_i + (f_sph + f_rep + f_pos + f_obs) Δt)          (eq. 9, 14)
//! ```
//!
//! then the detector of [`crate::detector`] and the conversion of [`crate::kinematics`].
//!
//! Every reading the paper leaves open is a named option ([`SphOptions`], [`DetectorParams`],
//! [`MemoryParams`]); [`SphParams::paper`] sets every option to the paper's reading and
//! [`SphParams::default`] is the project's working set.
//!
//! ## Implementation
//! Robots are sorted into a uniform cell grid of side κh each step (counting sort, O(N)); the
//! kernel of each neighbour pair is evaluated once, in a first pass that also builds a
//! neighbour list; the velocity-gradient/stress pass and the force pass then reuse it, reading a
//! neighbour as one 32-byte record. The three passes run row by row of cells in waves, so the
//! neighbour list only ever holds three rows (a large swarm's memory is its per-robot state). The obstacle term is summed from the points' side (each
//! collision point queries the robots' grid). All buffers are kept between steps: a warm step
//! allocates nothing. [`NeighborSearch::AllPairs`] keeps the O(N²) form as the reference the
//! grid is tested against.
//!
//! ## Files
//! - `options.rs`: the readings of the paper's ambiguities ([`SphOptions`] and its enums).
//! - `params.rs`: [`SphParams`], its validation, [`SphParams::paper`] / [`SphParams::default`],
//!   and the reference densities ([`rest_density_hex`], [`crowd_density`]).
//! - `scratch.rs`: the per-step arrays in cell (slot) order, and the 32-byte neighbour record.
//! - `passes.rs`: the pair passes (density, stress, force), fused over cell rows in bands.
//! - `obstacle.rs`: the obstacle term (eq. 13) and its scan arrays.
//! - `parallel.rs` (feature `parallel`): the same step over the threads of the current rayon
//!   pool, to the same bits.
//! - `step.rs`: the per-robot stages of a step (observe, sort, detect, integrate) and their
//!   order.
//! - `controller.rs`: [`SphController`], its construction, accessors and [`Controller`] impl.
//!
//! [`Controller`]: crate::controller::Controller
//! [`DetectorParams`]: crate::detector::DetectorParams
//! [`MemoryParams`]: crate::detector::MemoryParams

mod controller;
mod obstacle;
mod options;
#[cfg(feature = "parallel")]
mod parallel;
mod params;
mod passes;
mod route;
mod scratch;
mod step;

pub use controller::{ForceTerms, SphController};
pub use options::{Damping, NeighborSearch, SphOptions, StressForm};
pub use params::{
    CirculationParams, ReferenceAccelerations, SettleParams, SphParams, crowd_density, rest_density_hex,
};
pub use route::RouteParams;
