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
//! neighbour as one 32-byte record. The obstacle term is summed from the points' side (each
//! collision point queries the robots' grid). All buffers are kept between steps: a warm step
//! allocates nothing. [`NeighborSearch::AllPairs`] keeps the O(N²) form as the reference the
//! grid is tested against.

use alloc::vec::Vec;

use crate::controller::{Command, Controller, Observation, Targets, check_out};
use crate::detector::{
    self, CollisionMemory, DetectorCommand, DetectorParams, DetectorState, GapMeasure, MemoryParams,
    StagnationParams,
};
use crate::error::{CoreError, check};
use crate::grid::CellGrid;
use crate::isa::{COMPACT_SLACK, Candidates, Isa, Level};
use crate::kernel::{CutoffRule, Kernel, fast_exp_neg};
use crate::kinematics::DiffDrive;
use crate::math::{Real, Vector, clamp_norm, sqrt};

/// Which velocity the PD term damps (paper.md §6 items 2–3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Damping {
    /// `−K_d v_i` on the controller's velocity state (the intended reading).
    #[default]
    State,
    /// `−K_d v'_i` on the observed velocity (eq. 11).
    Observed,
    /// The paper's text literally: `−K_d de/dt` with `e = q_ref − q`, i.e. `+K_d v_i`
    /// (anti-damping; unstable, kept for study).
    PaperLiteral,
}

/// The factor on the divergence in the viscous stress (paper.md §6 item 9).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum StressForm {
    /// The paper's 3-D Newtonian factor 2/3.
    #[default]
    Paper,
    /// The exact 2-D traceless form, factor 1.
    Traceless2D,
}

impl StressForm {
    fn factor(self) -> Real {
        match self {
            StressForm::Paper => 2.0 / 3.0,
            StressForm::Traceless2D => 1.0,
        }
    }
}

/// How neighbours are found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum NeighborSearch {
    /// Uniform cell grid of side κh, O(N) at fixed density.
    #[default]
    Grid,
    /// Every pair, O(N²): the reference.
    AllPairs,
}

/// The readings of the paper's ambiguities that concern the SPH terms (paper.md §6).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SphOptions {
    /// Kernel cut-off rule (item 1). Default: distance ≤ κh.
    pub cutoff: CutoffRule,
    /// PD damping (items 2–3). Default: `−K_d v` on the controller state.
    pub damping: Damping,
    /// Divergence factor in the stress (item 9). Default: the paper's 2/3.
    pub stress: StressForm,
    /// Clamp negative pressure to zero (item 9). Default: off, as the paper relies on the
    /// attraction of negative pressure.
    pub clamp_negative_pressure: bool,
    /// Saturate `v_i` at V_max after the Euler step (item 8). Default: on.
    pub saturate: bool,
}

impl Default for SphOptions {
    fn default() -> Self {
        SphOptions {
            cutoff: CutoffRule::Distance,
            damping: Damping::State,
            stress: StressForm::Paper,
            clamp_negative_pressure: false,
            saturate: true,
        }
    }
}

/// Parameters of the SPH controller. Units are SI with the particle mass `m` as the mass unit
/// (in 2-D, ρ is then in m⁻²; only μ/m matters for the dynamics, so `m = 1` is a free choice).
///
/// The paper reports none of its gains. The defaults are set B of the project's prototype
/// study (research notes `prototype-findings.md`), chosen because the smaller kernel of the
/// dimensional analysis (h = 0.06 m) fails the Barricade: a wide kernel makes a line of
/// collision points act as one source, so the swarm flows round it.
///
/// [`SphParams::default`] switches on four extensions that [`SphParams::paper`] leaves off
/// (`docs/extensions.md`): slide detection ([`crate::detector::GapMeasure::Velocity`]), the
/// jam guard ([`DetectorParams::jam_guard`], 0.05 m), the stagnation detector
/// ([`crate::detector::StagnationParams`]) and the goal horizon ([`SphParams::goal_horizon`]).
/// The gains are the same in both.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SphParams {
    /// Control period Δt, s. Paper: 0.1.
    pub period: Real,
    /// Maximum speed V_max of the effective centre, m/s. Paper: 0.2.
    pub v_max: Real,
    /// Smoothing length h, m. Typical 0.06–0.3; default 0.25 (set B).
    pub h: Real,
    /// Cut-off factor κ (kernel support κh). Paper: 2.
    pub kappa: Real,
    /// Particle mass m (mass unit). Default 1.
    pub mass: Real,
    /// Rest density ρ0, m⁻² (with m = 1). Default 288 (set B: a hex lattice of spacing
    /// 0.06 m, as the prototype computed it; [`rest_density_hex`] gives the full-lattice sum).
    pub rest_density: Real,
    /// Stiffness K of the equation of state, m²/s² (K = c0²/γ with an artificial sound speed
    /// c0). Typical 0.006–0.05; default 0.03 (set B).
    pub stiffness: Real,
    /// Exponent γ of the Tait equation of state. Paper: 7.
    pub gamma: Real,
    /// Viscosity μ, m·(mass unit)/s in 2-D. Typical 0.5–5; default 2 (set B).
    pub viscosity: Real,
    /// Inter-robot repulsion gain K_rep (eq. 6), m⁴/s² per mass unit. Default 6.77e-3
    /// (set B: 1.3e-3 at h = 0.06 rescaled by (h/0.06)²).
    pub k_rep: Real,
    /// Extension (not in the paper): crowd-weighted repulsion with reference density ρ_r,
    /// m⁻². Each pair's term of eq. 6 is weighted by `min(1, ρ_r · ½(m/ρ_i + m/ρ_j))²`: full
    /// weight while the neighbourhood is no denser than ρ_r, falling as the square of the
    /// excess beyond it.
    ///
    /// Why: eq. 6 sums over every neighbour in the wide kernel (support 2h = 0.5 m), so on a
    /// cluster's rim it grows with the robot count like a 2-D Coulomb field, while the
    /// cohesion of the negative pressure (∝ ρ0/ρ² per pair) falls as 1/count. A swarm of 16 or
    /// more robots then settles wider than a 0.15 m goal disc. With the squared weight both
    /// internal terms fall alike, so the equilibrium no longer spreads with the count. Default
    /// 39 m⁻², the kernel density at the centre of the paper's eight robots packed at 0.05 m
    /// (38.97; [`crowd_density`]): the paper's swarm keeps eq. 6 as written. `None` (the
    /// paper): weight 1. Measured in `docs/extensions.md` ("More robots").
    pub repulsion_density: Option<Real>,
    /// Position gain K_p, s⁻². Typical 0.5–4; default 3.0 (set B).
    pub k_p: Real,
    /// Damping gain K_d, s⁻¹. Typical 1–4; default 2.0 (set B).
    pub k_d: Real,
    /// Obstacle-point repulsion gain K_obs (eq. 13), m⁴/s². Default 1.736e-2 (set B: 1e-3 at
    /// h = 0.06 rescaled by (h/0.06)²).
    pub k_obs: Real,
    /// Extension: a separate smoothing length for the obstacle term, m. `None` (the paper):
    /// the same h.
    pub h_obs: Option<Real>,
    /// Extension: cap on ‖f_obs‖, m/s². `None` (the paper): no cap.
    pub max_obs_accel: Option<Real>,
    /// Extension (not in the paper): the goal horizon δ, m. A collision point farther from a
    /// robot than the robot's target is not in its way, so its term in eq. 13 is weighted by
    /// `clamp((‖q_ref − q_i‖ + δ − ‖c_k − q_i‖)/δ, 0, 1)`: full weight up to the goal
    /// distance, fading to zero over δ beyond it.
    ///
    /// Why: points recorded beside or beyond the goal (a robot overshooting into the field
    /// wall, a pillar next to the goal disc, a straggler's stalls) otherwise keep repelling the
    /// swarm from the goal, so it never settles; with the wide kernel (support 2h = 0.5 m) a
    /// point 0.15 m behind the goal still beats f_pos at the goal. Obstacles on the way to the
    /// goal are closer than the goal and keep their full weight, so navigation is unchanged
    /// far from the goal. `None` (the paper): every point has full weight. Typical 0.02–0.1;
    /// default 0.05 (about a cap diameter; 0.1 measured the same).
    ///
    /// Measured (Table I, ideal, 50 trials; default against the default with only this off):
    /// Entry 50/50 6.14 s (50/50 6.43 s), Dense pillar 50/50 7.76 s (39/50 11.47 s), Barricade
    /// 50/50 10.13 s (50/50 10.40 s), Pocket maze 50/50 33.9 s (41/50 41.3 s). See
    /// `docs/extensions.md`.
    pub goal_horizon: Option<Real>,
    /// Regulariser of the 1/r of eq. 6, m: r ← max(r, r_min). Default 0.001 (paper.md §6
    /// item 7).
    pub r_min_rep: Real,
    /// Regulariser of the 1/r of eq. 13, m. Default 0.005 (paper.md §6 item 7).
    pub r_min_obs: Real,
    /// Robot (cap) radius r, m. The paper's robots carry a 45 mm cap: 0.0225.
    pub robot_radius: Real,
    /// The indirect collision detector (eq. 11–12).
    pub detector: DetectorParams,
    /// Bounds on the shared collision-point memory.
    pub memory: MemoryParams,
    /// Readings of the paper's ambiguities.
    pub options: SphOptions,
    /// Neighbour search.
    pub search: NeighborSearch,
    /// Differential-drive model (eq. 15).
    pub drive: DiffDrive,
}

impl Default for SphParams {
    fn default() -> Self {
        SphParams {
            period: 0.1,
            v_max: 0.2,
            h: 0.25,
            kappa: 2.0,
            mass: 1.0,
            rest_density: 288.0,
            stiffness: 0.03,
            gamma: 7.0,
            viscosity: 2.0,
            k_rep: 6.77e-3,
            repulsion_density: Some(39.0),
            k_p: 3.0,
            k_d: 2.0,
            k_obs: 1.736e-2,
            h_obs: None,
            max_obs_accel: None,
            goal_horizon: Some(0.05),
            r_min_rep: 0.001,
            r_min_obs: 0.005,
            robot_radius: 0.0225,
            detector: DetectorParams {
                gap: GapMeasure::Velocity,
                jam_guard: Some(0.075),
                stagnation: Some(StagnationParams::default()),
                ..DetectorParams::default()
            },
            memory: MemoryParams::default(),
            options: SphOptions::default(),
            search: NeighborSearch::Grid,
            drive: DiffDrive::TOIO,
        }
    }
}

impl SphParams {
    /// The project's gains with every option at the paper's own reading (paper.md §6): the
    /// reproduction run (`sph-obs-paper`).
    pub fn paper() -> Self {
        SphParams {
            repulsion_density: None,
            h_obs: None,
            max_obs_accel: None,
            goal_horizon: None,
            detector: DetectorParams::default(),
            memory: MemoryParams::default(),
            options: SphOptions::default(),
            ..Self::default()
        }
    }

    /// The plain SPH controller of Pac et al. (paper eq. 8): these parameters with the
    /// detector, and so the obstacle term, switched off.
    pub fn without_detection(mut self) -> Self {
        self.detector.enabled = false;
        self
    }

    /// Reject non-finite or out-of-range values; the error names the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("period", self.period, self.period > 0.0, "> 0 s")?;
        check("v_max", self.v_max, self.v_max > 0.0, "> 0 m/s")?;
        check("h", self.h, self.h > 0.0, "> 0 m")?;
        check("kappa", self.kappa, self.kappa > 0.0, "> 0")?;
        check("mass", self.mass, self.mass > 0.0, "> 0")?;
        check("rest_density", self.rest_density, self.rest_density > 0.0, "> 0 m^-2")?;
        check("stiffness", self.stiffness, self.stiffness >= 0.0, ">= 0 m^2/s^2")?;
        check("gamma", self.gamma, self.gamma >= 1.0, ">= 1")?;
        check("viscosity", self.viscosity, self.viscosity >= 0.0, ">= 0")?;
        check("k_rep", self.k_rep, self.k_rep >= 0.0, ">= 0")?;
        check("k_p", self.k_p, self.k_p >= 0.0, ">= 0 s^-2")?;
        check("k_d", self.k_d, self.k_d >= 0.0, ">= 0 s^-1")?;
        check("k_obs", self.k_obs, self.k_obs >= 0.0, ">= 0")?;
        if let Some(h) = self.h_obs {
            check("h_obs", h, h > 0.0, "> 0 m")?;
        }
        if let Some(a) = self.max_obs_accel {
            check("max_obs_accel", a, a > 0.0, "> 0 m/s^2")?;
        }
        if let Some(d) = self.goal_horizon {
            check("goal_horizon", d, d > 0.0, "> 0 m")?;
        }
        if let Some(r) = self.repulsion_density {
            check("repulsion_density", r, r > 0.0, "> 0 m^-2")?;
        }
        check("r_min_rep", self.r_min_rep, self.r_min_rep > 0.0, "> 0 m")?;
        check("r_min_obs", self.r_min_obs, self.r_min_obs > 0.0, "> 0 m")?;
        check("robot_radius", self.robot_radius, self.robot_radius > 0.0, "> 0 m")?;
        // The explicit Euler step of the PD loop is stable only for K_d Δt < 2.
        check("k_d", self.k_d, self.k_d * self.period < 2.0, "< 2 / period (explicit Euler stability)")?;
        self.detector.validate()?;
        self.memory.validate()?;
        self.drive.validate()
    }

    /// The interaction kernel these parameters define.
    pub fn kernel(&self) -> Kernel {
        Kernel::new(self.h, self.kappa, self.options.cutoff)
    }

    /// The kernel of the obstacle term.
    pub fn obstacle_kernel(&self) -> Kernel {
        Kernel::new(self.h_obs.unwrap_or(self.h), self.kappa, self.options.cutoff)
    }

    /// Magnitudes of the single terms at reference configurations, for checking a parameter
    /// set by hand (the gains must be rescaled whenever h changes).
    pub fn reference_accelerations(&self) -> ReferenceAccelerations {
        let k = self.kernel();
        let ko = self.obstacle_kernel();
        let rep = |r: Real| self.k_rep * k.w(r) / r.max(self.r_min_rep);
        let obs = |r: Real| self.k_obs * ko.w(r) / r.max(self.r_min_obs);
        ReferenceAccelerations {
            repulsion_at_contact: rep(2.0 * self.robot_radius),
            repulsion_at_60mm: rep(0.06),
            obstacle_at_30mm: obs(0.03),
            obstacle_at_60mm: obs(0.06),
            obstacle_at_100mm: obs(0.10),
            position_at_100mm: self.k_p * 0.1,
            max_negative_pressure: self.stiffness * self.rest_density,
        }
    }
}

/// What [`SphParams::reference_accelerations`] reports, m/s² (pressure in m/s² × m⁻²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceAccelerations {
    /// ‖f_rep‖ from one neighbour whose cap touches (distance 2r).
    pub repulsion_at_contact: Real,
    /// ‖f_rep‖ from one neighbour at 60 mm.
    pub repulsion_at_60mm: Real,
    /// ‖f_obs‖ from one point at 30 mm.
    pub obstacle_at_30mm: Real,
    /// ‖f_obs‖ from one point at 60 mm.
    pub obstacle_at_60mm: Real,
    /// ‖f_obs‖ from one point at 100 mm.
    pub obstacle_at_100mm: Real,
    /// ‖f_pos‖ at rest 100 mm from the goal.
    pub position_at_100mm: Real,
    /// The bound −Kρ0 of the pressure of an under-dense swarm.
    pub max_negative_pressure: Real,
}

/// Rest density of an infinite hexagonal lattice of spacing `spacing` (m): `Σ m W` over the
/// lattice points within the cut-off, including the centre. With h = 0.06, κ = 2 and
/// spacing 0.06 this is ≈ 320 (research notes paper.md §1.4).
pub fn rest_density_hex(h: Real, kappa: Real, spacing: Real, mass: Real) -> Real {
    let k = Kernel::new(h, kappa, CutoffRule::Distance);
    let rows = (k.cutoff / (spacing * 0.866_025_4)) as i32 + 1;
    let cols = (k.cutoff / spacing) as i32 + 2;
    let mut rho = 0.0;
    for r in -rows..=rows {
        let y = r as Real * spacing * 0.866_025_4;
        let shift = if r % 2 == 0 { 0.0 } else { 0.5 * spacing };
        for c in -cols..=cols {
            let x = c as Real * spacing + shift;
            rho += mass * k.w_r2(x * x + y * y);
        }
    }
    rho
}

/// Kernel density (m⁻²) at the centre of `count` robots packed on the `count` sites of a
/// hexagonal lattice of spacing `spacing` (m) nearest to one of them, that one included:
/// `Σ m W` over those sites. The reference density of [`SphParams::repulsion_density`] is this
/// for the paper's 8 robots at 0.05 m (38.97 with h = 0.25, κ = 2).
pub fn crowd_density(h: Real, kappa: Real, count: usize, spacing: Real, mass: Real) -> Real {
    let k = Kernel::new(h, kappa, CutoffRule::Distance);
    // Rings of sites up to a radius that holds `count` of them (each ring i has 6i sites).
    let rings = (1..).find(|&i: &i32| (3 * i * (i + 1) + 1) as usize >= count).unwrap_or(1);
    let mut r2: Vec<Real> = Vec::new();
    for a in -rings..=rings {
        for b in -rings..=rings {
            let (x, y) = ((a as Real + 0.5 * b as Real) * spacing, b as Real * spacing * 0.866_025_4);
            r2.push(x * x + y * y);
        }
    }
    r2.sort_by(Real::total_cmp);
    r2.iter().take(count).map(|&d2| mass * k.w_r2(d2)).sum()
}

/// The per-pair and per-robot force terms of one step, exposed for tests and analysis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceTerms {
    /// Density ρ_i, m⁻².
    pub density: Real,
    /// Pressure p_i.
    pub pressure: Real,
    /// f_sph (eq. 3), m/s².
    pub sph: Vector,
    /// f_rep (eq. 6), m/s².
    pub repulsion: Vector,
    /// f_pos (eq. 7), m/s².
    pub position: Vector,
    /// f_obs (eq. 13), m/s².
    pub obstacle: Vector,
}

impl ForceTerms {
    /// The total acceleration (eq. 14).
    pub fn total(&self) -> Vector {
        self.sph + self.repulsion + self.position + self.obstacle
    }
}

/// Fields of a [`Slot`] record.
const X: usize = 0;
const Y: usize = 1;
const VX: usize = 2;
const VY: usize = 3;
/// m/ρ.
const MR: usize = 4;
/// σ_xx/ρ², σ_xy/ρ², σ_yy/ρ².
const SXX: usize = 5;
const SXY: usize = 6;
const SYY: usize = 7;

/// What the pair passes read of a neighbour, in one 32-byte record so that a neighbour costs
/// one cache line: position and velocity (written when the robots are sorted), m/ρ (after
/// the density pass) and σ/ρ² (after the stress pass).
type Slot = [Real; 8];

/// Per-step scratch arrays, in cell order.
#[derive(Debug, Clone, Default)]
struct Scratch {
    // Positions again as two plain arrays, for the contiguous candidate scan of pass 1.
    px: Vec<Real>,
    py: Vec<Real>,
    rec: Vec<Slot>,
    rho: Vec<Real>,
    pressure: Vec<Real>,
    // Velocity gradient accumulators per slot: L_xx, L_xy, L_yx, L_yy.
    l: Vec<[Real; 4]>,
    // Force accumulators per slot: f_sph (x, y), then the unscaled f_rep (x, y).
    f: Vec<[Real; 4]>,
    // Pair list: each unordered neighbour pair once, as (a, j) with a < j in slot order;
    // the pairs of slot a are pr_start[a]..pr_start[a + 1]. 8 bytes a pair (j in `pj`, W in
    // `pw`: two plain arrays, so the kernel loop vectorises without shuffles), so the list
    // stays in cache at large N; offsets are recomputed from the positions. `pj` and `pw` are
    // fixed buffers whose length is a high-water mark.
    pr_start: Vec<u32>,
    pj: Vec<u32>,
    pw: Vec<Real>,
    // W / max(r², r_min²) of each pair (the repulsion factor of eq. 6), beside `pw`: the
    // division runs once per pair in the vectorised kernel loop, not in the force pass.
    pr_rep: Vec<Real>,
    // The active robots in index order (the slot order of `NeighborSearch::AllPairs`).
    all: Vec<u32>,
    // Slot of each original robot (u32::MAX if inactive).
    slot_of: Vec<u32>,
    // The collision points in the order the obstacle term scans them (point-grid order, or
    // memory order below the grid threshold), as two plain arrays.
    ox: Vec<Real>,
    oy: Vec<Real>,
    // `SphController::d_goal` in slot order, and the unscaled f_obs of each slot from the
    // point-side pass (`SphController::obstacle_pass`).
    d_goal: Vec<Real>,
    fox: Vec<Real>,
    foy: Vec<Real>,
}

/// The SPH swarm controller; with its detector enabled, the paper's method.
///
/// See the [module documentation](self) for the equations. Construct with
/// [`SphController::new`]; drive it through the [`Controller`] trait.
#[derive(Debug, Clone)]
pub struct SphController {
    params: SphParams,
    name: &'static str,
    kernel: Kernel,
    kernel_obs: Kernel,
    n: usize,
    /// Controller velocity state v_i, original order.
    vel: Vec<Vector>,
    det: Vec<DetectorState>,
    memory: CollisionMemory,
    grid: CellGrid,
    point_grid: CellGrid,
    /// Whether the obstacle term queries `point_grid` (more than [`POINT_GRID_THRESHOLD`]
    /// points) or scans every point.
    point_grid_on: bool,
    /// The memory revision that `point_grid` and the scan arrays `s.ox`/`s.oy` were built for.
    points_rev: Option<u64>,
    q: Vec<Vector>,
    /// ‖q_ref − q_i‖ of every robot this step, m (with the detector on: the stagnation
    /// detector's and the goal horizon's distance, computed once).
    d_goal: Vec<Real>,
    /// (sin θ, cos θ) of every robot's heading this step.
    sc: Vec<(Real, Real)>,
    v_obs: Vec<Vector>,
    /// Detections of this step per robot: bit flags `HIT_*`.
    hits: Vec<u8>,
    detections: u64,
    s: Scratch,
    terms: Vec<ForceTerms>,
    /// The instruction-set level the step runs on ([`Isa::detect`] unless set).
    isa: Isa,
}

/// `hits` flag: the tracking-gap detector (eq. 12) fired.
const HIT_COLLISION: u8 = 1;
/// `hits` flag: the stagnation detector fired.
const HIT_STAGNATION: u8 = 2;

/// The vector width the point-side obstacle pass pads its ranges to (four f32 lanes: SSE2,
/// the x86-64 baseline; NEON).
const LANES: usize = 4;

/// Below this many collision points the obstacle term scans them all; above, a grid is used.
const POINT_GRID_THRESHOLD: usize = 48;

/// Whether a collision point at squared distance `r2` acts on a robot whose goal horizon
/// reaches `reach` (∞ without a horizon): inside the support, not on the robot, and nearer than
/// the reach.
#[inline(always)]
fn point_acts(k: &Kernel, r2: Real, reach: Real) -> bool {
    r2 >= 1e-12 && r2 <= k.cutoff2 && r2 < reach * reach
}

/// The factor c of one collision point's term `c (q_i − c_k)` in eq. 13 at squared distance
/// `r2`, for a point that acts ([`point_acts`]): the kernel, faded over the last δ of the
/// horizon (`inv_delta` = 1/δ, 0 without a horizon), over max(r², r_min²). Branch-free, so
/// loops over it vectorise.
#[inline(always)]
fn point_factor(k: &Kernel, r2: Real, rmin2: Real, reach: Real, inv_delta: Real) -> Real {
    let w = k.alpha * fast_exp_neg(-r2 * k.inv_h2);
    let fade = (reach - sqrt(r2)) * inv_delta;
    let w = if inv_delta > 0.0 && fade < 1.0 { w * fade } else { w };
    w / if r2 > rmin2 { r2 } else { rmin2 }
}

impl SphController {
    /// A controller for `n` robots. Its name is `sph-obs` with the detector on and `sph`
    /// with it off.
    ///
    /// # Errors
    /// Invalid parameters ([`SphParams::validate`]).
    pub fn new(params: SphParams, n: usize) -> Result<Self, CoreError> {
        let name = if params.detector.enabled { "sph-obs" } else { "sph" };
        Self::with_name(params, n, name)
    }

    /// As [`SphController::new`] with an explicit name (e.g. `sph-obs-paper`).
    pub fn with_name(params: SphParams, n: usize, name: &'static str) -> Result<Self, CoreError> {
        params.validate()?;
        let mut c = SphController {
            params,
            name,
            kernel: params.kernel(),
            kernel_obs: params.obstacle_kernel(),
            n,
            vel: Vec::new(),
            det: Vec::new(),
            memory: CollisionMemory::new(params.memory),
            grid: CellGrid::new(),
            point_grid: CellGrid::new(),
            point_grid_on: false,
            points_rev: None,
            q: Vec::new(),
            d_goal: Vec::new(),
            sc: Vec::new(),
            v_obs: Vec::new(),
            hits: Vec::new(),
            detections: 0,
            s: Scratch::default(),
            terms: Vec::new(),
            isa: Isa::detect(),
        };
        c.reset();
        Ok(c)
    }

    /// The instruction-set level the step runs on: the widest this CPU has ([`Isa::detect`])
    /// unless [`SphController::set_isa`] chose another. Every level gives the same numbers.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Run the step on `isa` (to compare levels, or to measure one).
    ///
    /// # Errors
    /// [`CoreError::IsaUnavailable`] if this CPU does not run it ([`Isa::is_available`]).
    pub fn set_isa(&mut self, isa: Isa) -> Result<(), CoreError> {
        if !isa.is_available() {
            return Err(CoreError::IsaUnavailable(isa.name()));
        }
        self.isa = isa;
        Ok(())
    }

    /// The parameters.
    pub fn params(&self) -> &SphParams {
        &self.params
    }

    /// The controller's velocity state v_i of every robot, m/s.
    pub fn velocities(&self) -> &[Vector] {
        &self.vel
    }

    /// The observed velocities v'_i of the last step (eq. 11), m/s.
    pub fn observed_velocities(&self) -> &[Vector] {
        &self.v_obs
    }

    /// The effective centres of the last step, m.
    pub fn effective_centres(&self) -> &[Vector] {
        &self.q
    }

    /// The collision integrals I_i.
    pub fn integrals(&self) -> impl Iterator<Item = Real> + '_ {
        self.det.iter().map(|d| d.integral)
    }

    /// Number of detections so far (including merged ones that added no point).
    pub fn detections(&self) -> u64 {
        self.detections
    }

    /// The force terms of every robot in the last step (original order).
    pub fn force_terms(&self) -> &[ForceTerms] {
        &self.terms
    }

    /// Add a collision point by hand (e.g. shared from another swarm, or a known hazard).
    pub fn add_collision_point(&mut self, c: Vector) -> Result<bool, CoreError> {
        if !crate::math::is_finite(&c) {
            return Err(CoreError::NonFiniteInput { what: "collision point", index: 0, value: c.x as f64 });
        }
        Ok(self.memory.insert(c))
    }

    /// Overwrite the velocity state (e.g. to start from the robots' current motion).
    pub fn set_velocities(&mut self, v: &[Vector]) -> Result<(), CoreError> {
        if v.len() != self.n {
            return Err(CoreError::LengthMismatch { what: "velocities", got: v.len(), expected: self.n });
        }
        for (i, x) in v.iter().enumerate() {
            if !crate::math::is_finite(x) {
                return Err(CoreError::NonFiniteInput { what: "velocity", index: i, value: x.x as f64 });
            }
        }
        self.vel.copy_from_slice(v);
        Ok(())
    }

    /// The Tait equation of state (eq. 5) for every slot, `rho` → `out`.
    #[inline(always)]
    fn pressures(p: &SphParams, rho: &[Real], out: &mut [Real]) {
        let eos = |pow: Real| {
            let pr = p.stiffness * p.rest_density * (pow - 1.0);
            if p.options.clamp_negative_pressure && pr < 0.0 { 0.0 } else { pr }
        };
        // Two loops, not a branch per robot: the optimiser treats `powf` as pure and would
        // otherwise evaluate it for every robot even with γ = 7.
        if p.gamma == 7.0 {
            for (o, &rho) in out.iter_mut().zip(rho) {
                let ratio = rho / p.rest_density;
                let r2 = ratio * ratio;
                *o = eos(r2 * r2 * r2 * ratio);
            }
        } else {
            for (o, &rho) in out.iter_mut().zip(rho) {
                *o = eos(nalgebra::ComplexField::powf(rho / p.rest_density, p.gamma));
            }
        }
    }

    /// Pass 1: the pair list and the density, in slot order. Each unordered pair of
    /// neighbours is found once (a forward half shell of cells), filtered on the squared
    /// distance, and its kernel evaluated once in one contiguous (vectorising) loop.
    #[inline(always)]
    fn pass_density<L: Level>(&mut self, count: usize, level: L) {
        let s = &mut self.s;
        let k = self.kernel;
        let m = self.params.mass;
        let mut used = 0usize;
        // Every entry is written below: resizing (not clearing) sets no memory in steady state.
        s.pr_start.resize(count + 1, 0);
        for a in 0..count {
            s.pr_start[a] = used as u32;
            let pa = Vector::new(s.px[a], s.py[a]);
            let ranges = match self.params.search {
                NeighborSearch::Grid => self.grid.half_shell_ranges(a as u32),
                NeighborSearch::AllPairs => [(a as u32 + 1, count as u32), (0, 0)],
            };
            // The candidates, and the room a vector compaction stores beyond them.
            let total: usize = ranges.iter().map(|&(lo, hi)| hi.saturating_sub(lo) as usize).sum();
            let room = total + COMPACT_SLACK;
            if s.pj.len() < used + room {
                let want = (used + room).max(2 * s.pj.len());
                s.pj.resize(want, 0);
                s.pw.resize(want, 0.0);
            }
            // Local slices of exactly that: no reloads, one bounds check.
            let (oj, ow) = (&mut s.pj[used..used + room], &mut s.pw[used..used + room]);
            let mut kept = 0usize;
            let c = Candidates { a: [pa.x, pa.y], px: &s.px, py: &s.py, cutoff2: k.cutoff2 };
            for (lo, hi) in ranges {
                let (lo, hi) = (lo as usize, hi as usize);
                if lo >= hi {
                    continue;
                }
                kept += level.compact(&c, lo, hi, &mut oj[kept..], &mut ow[kept..]);
            }
            used += kept;
        }
        s.pr_start[count] = used as u32;
        // W from r², in place, and the repulsion factor W/max(r², r_min²), once per pair
        // (vectorises).
        let (alpha, c) = (k.alpha, -k.inv_h2);
        let rmin2 = self.params.r_min_rep * self.params.r_min_rep;
        if s.pr_rep.len() < used {
            s.pr_rep.resize(s.pj.len().max(used), 0.0);
        }
        for (w, q) in s.pw[..used].iter_mut().zip(&mut s.pr_rep[..used]) {
            let r2 = *w;
            *w = alpha * fast_exp_neg(r2 * c);
            *q = *w / if r2 > rmin2 { r2 } else { rmin2 };
        }
        s.rho.clear();
        s.rho.resize(count, m * k.w0());
        let rho = &mut s.rho[..count];
        for a in 0..count {
            let (b, e) = (s.pr_start[a] as usize, s.pr_start[a + 1] as usize);
            let mut acc = 0.0;
            for (&j, &w) in s.pj[b..e].iter().zip(&s.pw[b..e]) {
                acc += w;
                rho[j as usize] += m * w;
            }
            rho[a] += m * acc;
        }
        for (r, &rho) in s.rec[..count].iter_mut().zip(rho.iter()) {
            r[MR] = m / rho;
        }
    }

    /// Pass 2: pressure, velocity gradient and σ/ρ², in slot order.
    #[inline(always)]
    fn pass_stress(&mut self, count: usize) {
        let mu = self.params.viscosity;
        let f = self.params.options.stress.factor();
        let c_grad = -2.0 * self.kernel.inv_h2;
        let s = &mut self.s;
        // Every entry is written below: resizing (not clearing) sets no memory in steady state.
        s.pressure.resize(count, 0.0);
        Self::pressures(&self.params, &s.rho[..count], &mut s.pressure[..count]);
        s.l.clear();
        s.l.resize(count, [0.0; 4]);
        let l = &mut s.l[..count];
        let rec = &s.rec[..count];
        for a in 0..count {
            let (b, e) = (s.pr_start[a] as usize, s.pr_start[a + 1] as usize);
            let ra = &rec[a];
            let (xa, ya, vxa, vya, cj) = (ra[X], ra[Y], ra[VX], ra[VY], ra[MR]);
            let mut acc = [0.0; 4];
            for (&j, &w) in s.pj[b..e].iter().zip(&s.pw[b..e]) {
                let j = j as usize;
                let rj = &rec[j];
                // ∇_a W_aj = c_grad w (q_a − q_j);  ∇_j W_ja = −∇_a W_aj.
                let c = c_grad * w;
                let (gx, gy) = (c * (xa - rj[X]), c * (ya - rj[Y]));
                let (dvx, dvy) = (rj[VX] - vxa, rj[VY] - vya);
                // L_a += (m/ρ_j) (v_j − v_a) ⊗ ∇_a W;  L_j += (m/ρ_a) (v_a − v_j) ⊗ ∇_j W
                //                                           = (m/ρ_a) (v_j − v_a) ⊗ ∇_a W.
                let ca = rj[MR];
                let t = [dvx * gx, dvx * gy, dvy * gx, dvy * gy];
                let lj = &mut l[j];
                for k in 0..4 {
                    acc[k] += ca * t[k];
                    lj[k] += cj * t[k];
                }
            }
            for k in 0..4 {
                l[a][k] += acc[k];
            }
        }
        for a in 0..count {
            let [lxx, lxy, lyx, lyy] = s.l[a];
            let div = lxx + lyy;
            let p = s.pressure[a];
            let sxx = -p + mu * (2.0 * lxx - f * div);
            let syy = -p + mu * (2.0 * lyy - f * div);
            let sxy = mu * (lyx + lxy);
            let inv_r2 = 1.0 / (s.rho[a] * s.rho[a]);
            let r = &mut s.rec[a];
            r[SXX] = sxx * inv_r2;
            r[SXY] = sxy * inv_r2;
            r[SYY] = syy * inv_r2;
        }
    }

    /// Pass 3: f_sph and f_rep, in slot order; each pair's terms are applied to both robots
    /// with opposite signs.
    #[inline(always)]
    fn pass_force(&mut self, count: usize) {
        match self.params.repulsion_density {
            None => self.pass_force_with::<false>(count, 0.0),
            Some(rho_r) => self.pass_force_with::<true>(count, 0.5 * rho_r / self.params.mass),
        }
    }

    /// [`Self::pass_force`] with the repulsion crowd-weighted (`WEIGHTED`: by
    /// `min(1, half_rho_r (m/ρ_a + m/ρ_j))²`, `half_rho_r` = ρ_r/(2m)) or not; two monomorphs
    /// so that the paper's form runs the same instructions as before the option existed.
    #[inline(always)]
    fn pass_force_with<const WEIGHTED: bool>(&mut self, count: usize, half_rho_r: Real) {
        let m = self.params.mass;
        let c_grad = -2.0 * self.kernel.inv_h2;
        let s = &mut self.s;
        s.f.clear();
        s.f.resize(count, [0.0; 4]);
        let out = &mut s.f[..count];
        let rec = &s.rec[..count];
        for a in 0..count {
            let (b, e) = (s.pr_start[a] as usize, s.pr_start[a + 1] as usize);
            let ra = &rec[a];
            let (xa, ya, axx, axy, ayy) = (ra[X], ra[Y], ra[SXX], ra[SXY], ra[SYY]);
            let mra = ra[MR];
            let mut acc = [0.0; 4];
            for ((&j, &w), &cr) in s.pj[b..e].iter().zip(&s.pw[b..e]).zip(&s.pr_rep[b..e]) {
                let j = j as usize;
                let rj = &rec[j];
                let cr = if WEIGHTED {
                    let x = (half_rho_r * (mra + rj[MR])).min(1.0);
                    cr * (x * x)
                } else {
                    cr
                };
                let (dx, dy) = (xa - rj[X], ya - rj[Y]);
                let c = m * c_grad * w;
                let (gx, gy) = (c * dx, c * dy);
                let (txx, txy, tyy) = (axx + rj[SXX], axy + rj[SXY], ayy + rj[SYY]);
                let t = [txx * gx + txy * gy, txy * gx + tyy * gy, cr * dx, cr * dy];
                let oj = &mut out[j];
                for k in 0..4 {
                    acc[k] += t[k];
                    oj[k] -= t[k];
                }
            }
            for k in 0..4 {
                out[a][k] += acc[k];
            }
        }
    }

    /// f_obs of eq. 13 at `q`, for a robot at distance `d_goal` from its target, summed in
    /// the order of `s.ox`/`s.oy`.
    #[inline(always)]
    fn obstacle_force(&self, q: Vector, d_goal: Real) -> Vector {
        let (ox, oy) = (&self.s.ox, &self.s.oy);
        if ox.is_empty() || self.params.k_obs == 0.0 {
            return Vector::zeros();
        }
        let k = self.kernel_obs;
        let rmin2 = self.params.r_min_obs * self.params.r_min_obs;
        // Goal horizon: points beyond d_goal + δ are skipped, points in the band are faded.
        let (reach, inv_delta) = match self.params.goal_horizon {
            Some(delta) => (d_goal + delta, 1.0 / delta),
            None => (Real::INFINITY, 0.0),
        };
        let ranges = if self.point_grid_on {
            self.point_grid.candidate_ranges(&q)
        } else {
            [(0, ox.len() as u32), (0, 0), (0, 0)]
        };
        let (mut fx, mut fy) = (0.0, 0.0);
        for (lo, hi) in ranges {
            let (lo, hi) = (lo as usize, hi as usize);
            if lo >= hi {
                continue;
            }
            for (&cx, &cy) in ox[lo..hi].iter().zip(&oy[lo..hi]) {
                let (dx, dy) = (q.x - cx, q.y - cy);
                let r2 = dx * dx + dy * dy;
                // Most candidates are outside the support or the horizon: the cheap test first.
                if point_acts(&k, r2, reach) {
                    let c = point_factor(&k, r2, rmin2, reach, inv_delta);
                    fx += dx * c;
                    fy += dy * c;
                }
            }
        }
        self.obstacle_gain(fx, fy)
    }

    /// K_obs and the optional cap applied to a summed eq. 13.
    #[inline(always)]
    fn obstacle_gain(&self, fx: Real, fy: Real) -> Vector {
        let f = Vector::new(fx, fy) * self.params.k_obs;
        match self.params.max_obs_accel {
            Some(cap) => clamp_norm(f, cap),
            None => f,
        }
    }

    /// Whether [`SphController::obstacle_pass`] can stand in for per-robot
    /// [`SphController::obstacle_force`] queries: the robots' grid must be fine enough for the
    /// obstacle support (κ h_obs ≤ κ h).
    #[inline(always)]
    fn point_side(&self) -> bool {
        self.params.detector.enabled
            && self.params.search == NeighborSearch::Grid
            && self.kernel_obs.cutoff <= self.kernel.cutoff
    }

    /// The sums of eq. 13 for every robot, taken from the points' side: each collision point
    /// queries the robots' cell grid once, instead of every robot querying the points'. A
    /// point is applied to its robots in the order of `s.ox`/`s.oy`, the order in which
    /// [`SphController::obstacle_force`] sums them, so both give the same numbers.
    #[inline(always)]
    fn obstacle_pass(&mut self, count: usize) {
        let s = &mut self.s;
        for v in [&mut s.fox, &mut s.foy] {
            v.clear();
            v.resize(count, 0.0);
        }
        if s.ox.is_empty() || self.params.k_obs == 0.0 {
            return;
        }
        let k = self.kernel_obs;
        let rmin2 = self.params.r_min_obs * self.params.r_min_obs;
        // Without a horizon every robot's reach is infinite and nothing fades (δ⁻¹ = 0).
        let (delta, inv_delta) = self.params.goal_horizon.map_or((Real::INFINITY, 0.0), |d| (d, 1.0 / d));
        for (&cx, &cy) in s.ox.iter().zip(&s.oy) {
            let ranges = self.grid.candidate_ranges(&Vector::new(cx, cy));
            for (r, &(lo, hi)) in ranges.iter().enumerate() {
                let (lo, hi) = (lo as usize, hi as usize);
                if lo >= hi {
                    continue;
                }
                // Branch-free over the range (it vectorises): a candidate outside the support
                // or the horizon adds an exact zero, so the sums equal `obstacle_force`'s.
                // Hence the range may also be stretched to a whole number of vector lanes, up
                // to the next range (so that no robot is visited twice) or the last slot.
                let limit = ranges[r + 1..].iter().find(|&&(a, b)| a < b).map_or(count, |&(a, _)| a as usize);
                let hi = (lo + (hi - lo).next_multiple_of(LANES)).min(limit).max(hi);
                let (xs, ys, dg) = (&s.px[lo..hi], &s.py[lo..hi], &s.d_goal[lo..hi]);
                let (fx, fy) = (&mut s.fox[lo..hi], &mut s.foy[lo..hi]);
                for t in 0..xs.len() {
                    let (dx, dy) = (xs[t] - cx, ys[t] - cy);
                    let (r2, reach) = (dx * dx + dy * dy, dg[t] + delta);
                    let c = point_factor(&k, r2, rmin2, reach, inv_delta);
                    let c = if point_acts(&k, r2, reach) { c } else { 0.0 };
                    fx[t] += dx * c;
                    fy[t] += dy * c;
                }
            }
        }
    }

    /// Effective centres, observed velocities and detector integrals (eq. 11–12), per robot.
    #[inline(always)]
    fn observe(&mut self, obs: &Observation<'_>) {
        let n = self.n;
        let p = self.params;
        let dt = p.period;
        // Three loops, so that the trigonometry, the goal distances and the detector's
        // divisions each run back to back (the last two vectorise or pipeline).
        for ((r, sc), q) in obs.robots.iter().zip(&mut self.sc).zip(&mut self.q) {
            let (sn, cs) = crate::math::sin_cos(r.heading);
            *sc = (sn, cs);
            *q = r.position + Vector::new(cs, sn) * p.drive.offset;
        }
        if p.detector.enabled {
            let dist = |d: &mut Real, q: &Vector, g: Vector| *d = sqrt((g - q).norm_squared());
            match obs.targets {
                Targets::Single(g) => self.d_goal.iter_mut().zip(&self.q).for_each(|(d, q)| dist(d, q, g)),
                Targets::PerRobot(gs) => {
                    self.d_goal.iter_mut().zip(&self.q).zip(gs).for_each(|((d, q), &g)| dist(d, q, g))
                }
            }
        }
        for i in 0..n {
            if obs.is_active(i) {
                let first = self.det[i].prev_q.is_none();
                let (v, hit) = detector::update(&p.detector, &mut self.det[i], self.q[i], dt, p.v_max);
                self.v_obs[i] = v;
                self.hits[i] = if hit { HIT_COLLISION } else { 0 };
                if let Some(st) = &p.detector.stagnation
                    && p.detector.enabled
                    && !first
                    && detector::update_stagnation(st, &mut self.det[i], v, self.d_goal[i])
                    && (!st.near_points_only || self.terms[i].obstacle != Vector::zeros())
                {
                    self.hits[i] |= HIT_STAGNATION;
                }
            } else {
                self.det[i] = DetectorState::default();
                self.vel[i] = Vector::zeros();
                self.v_obs[i] = Vector::zeros();
                self.hits[i] = 0;
            }
        }
    }

    /// Sort the active robots into cell order and fill the slot arrays; returns their count.
    #[inline(always)]
    fn sort_into_slots(&mut self, obs: &Observation<'_>) -> usize {
        let n = self.n;
        let p = self.params;
        if p.search == NeighborSearch::Grid {
            self.grid.build(&self.q, self.kernel.cutoff, |i| obs.is_active(i));
        } else {
            // One candidate range holding every active robot in index order.
            self.s.all.clear();
            self.s.all.extend((0..n as u32).filter(|&i| obs.is_active(i as usize)));
        }
        let s = &mut self.s;
        let order = if p.search == NeighborSearch::Grid { self.grid.order() } else { &s.all };
        let count = order.len();
        // Gathers into cell order, one array at a time (each loop is a plain indexed copy).
        let (q, vel, d_goal) = (&self.q, &self.vel, &self.d_goal);
        s.px.clear();
        s.px.extend(order.iter().map(|&i| q[i as usize].x));
        s.py.clear();
        s.py.extend(order.iter().map(|&i| q[i as usize].y));
        s.d_goal.clear();
        s.d_goal.extend(order.iter().map(|&i| d_goal[i as usize]));
        s.rec.clear();
        s.rec.extend(order.iter().map(|&i| {
            let (q, v) = (q[i as usize], vel[i as usize]);
            let mut r = [0.0; 8];
            (r[X], r[Y], r[VX], r[VY]) = (q.x, q.y, v.x, v.y);
            r
        }));
        if count < n {
            // Inactive robots have no slot; with every robot active the loop below writes all.
            s.slot_of.iter_mut().for_each(|x| *x = u32::MAX);
        }
        for (a, &i) in order.iter().enumerate() {
            s.slot_of[i as usize] = a as u32;
        }
        count
    }

    /// Record this step's detections in robot order (deterministic), after the optional jam
    /// guard.
    #[inline(always)]
    fn record_detections(&mut self) {
        let p = self.params;
        for i in 0..self.n {
            if self.hits[i] == 0 {
                continue;
            }
            if self.hits[i] & HIT_COLLISION == 0 {
                // Stagnation only: a virtual point where the robot hovers (no jam guard: the
                // robot is still, it pushes against nothing).
                self.detections += 1;
                self.memory.insert(self.q[i]);
                continue;
            }
            let cmd = self.det[i].prev_cmd;
            if let Some(g) = p.detector.jam_guard
                && self.jammed(self.s.slot_of[i] as usize, cmd, g)
            {
                continue;
            }
            self.detections += 1;
            self.memory.insert(detector::place(&p.detector, self.q[i], cmd));
        }
    }

    /// Rebuild the obstacle term's scan arrays (and point grid) when the memory changed.
    #[inline(always)]
    fn refresh_points(&mut self) {
        if self.points_rev != Some(self.memory.revision()) {
            let pts = self.memory.points();
            let s = &mut self.s;
            s.ox.clear();
            s.oy.clear();
            self.point_grid_on = pts.len() > POINT_GRID_THRESHOLD;
            if self.point_grid_on {
                self.point_grid.build(pts, self.kernel_obs.cutoff, |_| true);
                for &k in self.point_grid.order() {
                    s.ox.push(pts[k as usize].x);
                    s.oy.push(pts[k as usize].y);
                }
            } else {
                s.ox.extend(pts.iter().map(|p| p.x));
                s.oy.extend(pts.iter().map(|p| p.y));
            }
            self.points_rev = Some(self.memory.revision());
        }
    }

    /// Sum the terms, integrate (eq. 9, 14) and convert (eq. 15), in the caller's robot order.
    #[inline(always)]
    fn integrate(&mut self, obs: &Observation<'_>, out: &mut [Command], point_side: bool) {
        let p = self.params;
        let dt = p.period;
        for i in 0..self.n {
            let slot = self.s.slot_of[i];
            if slot == u32::MAX {
                // Inactive: `observe` zeroed its velocity, so it is commanded to stand still.
                self.terms[i] = ForceTerms::default();
                continue;
            }
            let a = slot as usize;
            let q = self.q[i];
            let damped = match p.options.damping {
                Damping::State => self.vel[i],
                Damping::Observed => self.v_obs[i],
                Damping::PaperLiteral => -self.vel[i],
            };
            let terms = ForceTerms {
                density: self.s.rho[a],
                pressure: self.s.pressure[a],
                sph: Vector::new(self.s.f[a][0], self.s.f[a][1]),
                repulsion: Vector::new(self.s.f[a][2], self.s.f[a][3]) * p.k_rep,
                position: (obs.targets.get(i) - q) * p.k_p - damped * p.k_d,
                obstacle: if point_side {
                    self.obstacle_gain(self.s.fox[a], self.s.foy[a])
                } else if p.detector.enabled {
                    self.obstacle_force(q, self.d_goal[i])
                } else {
                    Vector::zeros()
                },
            };
            let mut v = self.vel[i] + terms.total() * dt;
            if p.options.saturate {
                v = clamp_norm(v, p.v_max);
            }
            if !crate::math::is_finite(&v) {
                // Only reachable with overflowing input (|q| ~ 1e38): stop rather than emit NaN.
                v = Vector::zeros();
            }
            self.vel[i] = v;
            self.terms[i] = terms;
        }
        // The conversion in a loop of its own: it depends on nothing above but `vel`, so its
        // divisions pipeline across robots.
        for (((out_i, &(sn, cs)), &v), det) in out.iter_mut().zip(&self.sc).zip(&self.vel).zip(&mut self.det)
        {
            let cmd = p.drive.command_sin_cos(sn, cs, v);
            det.prev_cmd = match p.detector.command {
                DetectorCommand::Saturated => v,
                DetectorCommand::Achieved => cmd.velocity,
            };
            *out_i = cmd;
        }
    }

    /// Whether another robot blocks robot in slot `a` in its commanded direction.
    #[inline(always)]
    fn jammed(&self, a: usize, cmd: Vector, dist: Real) -> bool {
        let n = sqrt(cmd.norm_squared());
        if n < 1e-6 {
            return false;
        }
        let u = cmd / n;
        let s = &self.s;
        let pa = Vector::new(s.px[a], s.py[a]);
        let count = s.px.len() as u32;
        let ranges = match self.params.search {
            NeighborSearch::Grid if dist <= self.kernel.cutoff => self.grid.candidate_ranges(&pa),
            _ => [(0, count), (0, 0), (0, 0)],
        };
        ranges.iter().any(|&(lo, hi)| {
            (lo..hi).any(|b| {
                // The neighbour lies along d = q_b − q_a.
                let d = Vector::new(s.px[b as usize], s.py[b as usize]) - pa;
                let r = sqrt(d.norm_squared());
                b as usize != a && r < dist && d.dot(&u) > 0.5 * r
            })
        })
    }
}

impl Controller for SphController {
    fn name(&self) -> &'static str {
        self.name
    }

    fn robot_count(&self) -> usize {
        self.n
    }

    fn period(&self) -> Real {
        self.params.period
    }

    fn drive(&self) -> &DiffDrive {
        &self.params.drive
    }

    fn collision_points(&self) -> &[Vector] {
        self.memory.points()
    }

    fn reset(&mut self) {
        let n = self.n;
        self.vel.clear();
        self.vel.resize(n, Vector::zeros());
        self.det.clear();
        self.det.resize(n, DetectorState::default());
        self.q.clear();
        self.q.resize(n, Vector::zeros());
        self.d_goal.clear();
        self.d_goal.resize(n, 0.0);
        self.sc.clear();
        self.sc.resize(n, (0.0, 1.0));
        self.v_obs.clear();
        self.v_obs.resize(n, Vector::zeros());
        self.hits.clear();
        self.hits.resize(n, 0);
        self.terms.clear();
        self.terms.resize(n, ForceTerms::default());
        self.memory.clear();
        self.point_grid_on = false;
        self.points_rev = None;
        self.detections = 0;
        let s = &mut self.s;
        for v in [&mut s.px, &mut s.py, &mut s.rho, &mut s.pressure] {
            v.clear();
            v.reserve(n);
        }
        s.rec.clear();
        s.rec.reserve(n);
        s.slot_of.clear();
        s.slot_of.resize(n, u32::MAX);
    }

    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        obs.validate(self.n)?;
        check_out(out, self.n)?;
        // The passes are all `#[inline(always)]`, so each level compiles them anew.
        let isa = self.isa;
        isa.run(StepJob { c: self, obs, out });
        Ok(())
    }
}

/// [`SphController::step_passes`] as an [`isa::Job`](crate::isa::Job).
struct StepJob<'a, 'o> {
    c: &'a mut SphController,
    obs: &'a Observation<'o>,
    out: &'a mut [Command],
}

impl crate::isa::Job for StepJob<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Level>(self, level: L) {
        self.c.step_passes(self.obs, self.out, level);
    }
}

impl SphController {
    /// One step after the input checks: the passes in order.
    #[inline(always)]
    fn step_passes<L: Level>(&mut self, obs: &Observation<'_>, out: &mut [Command], level: L) {
        self.observe(obs);
        let count = self.sort_into_slots(obs);
        self.pass_density(count, level);
        self.record_detections();
        self.refresh_points();
        self.pass_stress(count);
        self.pass_force(count);
        let point_side = self.point_side();
        if point_side {
            self.obstacle_pass(count);
        }
        self.integrate(obs, out, point_side);
    }
}
