//! The indirect collision detector (paper eq. 11–12) and the swarm's shared memory of
//! collision points.
//!
//! A robot cannot see obstacles. It infers a collision from the gap between the speed it was
//! commanded and the speed it was observed to move at:
//!
//! ```text
//! v'_i  = (q_i(t) − q_i(t − Δt)) / Δt                                   (eq. 11)
//! I_i  ← max(0, I_i + | ‖v_i^cmd‖ − ‖v'_i‖ | / V_max − ζ)               (eq. 12, clamped)
//! I_i ≥ I_thr  ⇒  record c = q_i(t) in the shared list, I_i ← 0
//! ```
//!
//! The clamp at zero is not in the paper but is required: without it, good tracking drives
//! the integral ever more negative and nothing can be detected after a while of free
//! running (docs/paper-notes.md §1.2 E10). It can still be switched off, for study.

use alloc::vec::Vec;

use crate::error::{CoreError, check};
use crate::math::{Real, Vector, sqrt};

/// How the tracking gap of eq. 12 is measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum GapMeasure {
    /// The paper: difference of speeds, `| ‖v_cmd‖ − ‖v'‖ |`. Blind to a robot sliding along
    /// a wall at nearly its commanded speed.
    #[default]
    Speed,
    /// Extension: norm of the velocity difference, `‖v_cmd − v'‖`. Also sees a slide (the
    /// direction changes even when the speed does not).
    Velocity,
}

/// Which command the detector compares the observed motion with (docs/paper-notes.md §6 item 5).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum DetectorCommand {
    /// The controller's velocity of the previous cycle after V_max saturation (the paper's
    /// v_i of eq. 9).
    #[default]
    Saturated,
    /// The velocity the previous cycle's wheel speeds produce (after wheel saturation). Equal
    /// to `Saturated` whenever the wheels do not saturate.
    Achieved,
}

/// Where a detected collision point is placed (docs/paper-notes.md §6 item 6).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum PointPlacement {
    /// The paper: the detecting robot's effective centre at detection time.
    #[default]
    RobotCentre,
    /// Extension: the estimated contact, `ahead` metres in front of the effective centre along
    /// the last commanded direction (the robot centre when the command was zero).
    Ahead {
        /// Distance ahead of the effective centre, m. Typical: the cap radius, 0.0225.
        ahead: Real,
    },
}

/// Parameters of the detector. [`DetectorParams::default`] is the paper's detector (every
/// option at the paper's reading, extensions off); [`crate::sph::SphParams::default`] switches
/// the project's extensions on ([`GapMeasure::Velocity`], [`StagnationParams`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct DetectorParams {
    /// Detection on or off (off = the plain SPH controller of Pac et al.).
    pub enabled: bool,
    /// Threshold I_thr of the integral, dimensionless (cycles × normalised gap). Typical
    /// 1–5; default 2.0 (docs/paper-notes.md §1.4 \[S\]: a stalled robot is detected after
    /// ⌈I_thr/(1 − ζ)⌉ = 3 cycles).
    pub threshold: Real,
    /// Tolerance ζ subtracted each cycle, dimensionless (fraction of V_max). Must exceed the
    /// normal tracking error. Typical 0.1–0.5; default 0.3 (docs/paper-notes.md §1.4 \[S\]).
    pub zeta: Real,
    /// Clamp the integral at zero (required for detection after free running; docs/paper-notes.md §6
    /// item 4).
    pub clamp: bool,
    /// How the gap is measured. Paper: [`GapMeasure::Speed`]. The project default
    /// ([`crate::sph::SphParams::default`]) is the extension [`GapMeasure::Velocity`] (slide
    /// detection): walls met obliquely (pocket arms, disc flanks) get points too
    /// (`docs/extensions.md` §1; measured in its Table I ablation, row "− slide detection").
    pub gap: GapMeasure,
    /// Which command is compared.
    pub command: DetectorCommand,
    /// Where the point is placed.
    pub placement: PointPlacement,
    /// Optional guard against robot–robot jams (off by default): a detection is ignored while
    /// another robot's effective centre lies within this distance (m) and within ±60° of the
    /// commanded direction.
    ///
    /// `None` here and in the paper reading. [`crate::sph::SphParams::default`]: 0.075 =
    /// 2(r + d) + 5 mm, the largest distance between the effective centres of two robots
    /// whose caps touch (r = 0.0225 m cap radius, d = 0.0125 m centre offset). With slide
    /// detection a robot pushed by its neighbours in a clog (doorway, pillar gap) would
    /// otherwise record points inside the free passage; 0.075 is the reach at which the guard
    /// also sees the touching pairs whose effective centres point apart (`docs/extensions.md`
    /// §1b and §4, measured there).
    pub jam_guard: Option<Real>,
    /// Extension (not in the paper): the stagnation detector, see [`StagnationParams`].
    /// `None` (the paper): only the tracking gap of eq. 12 records points.
    pub stagnation: Option<StagnationParams>,
    /// Extension (not in the paper): forget a gap point once a robot's body covers the place
    /// its obstacle would be, see [`ClearingParams`]. `None` (the paper): points are kept.
    pub clearing: Option<ClearingParams>,
}

/// Extension: free-space clearing of gap points.
///
/// **What.** A point of the tracking-gap detector (eq. 12) also stores its *witness*: the
/// place its obstacle would be, `w = b + (r + depth) û` with `b` the detecting robot's body
/// centre, `r` its cap radius ([`crate::sph::SphParams::robot_radius`]) and `û` the direction
/// of the missing motion `v_cmd − v'` (the command's direction if the gap has none). Each
/// cycle, a point whose witness lies inside a robot's body (body centre closer than `r`) is
/// forgotten. Stagnation points have no witness: they mark where a robot hovers, not a solid.
///
/// **Why.** No obstacle can be where a robot's body is. At a wall, `û` points into the wall
/// (a stall misses the command, a slide misses its normal part), so the witness lies `depth`
/// behind the surface and no body reaches it. A robot pushed or blocked by a neighbour misses
/// motion towards that neighbour, so the witness lies inside the neighbour's body or in the
/// space the crowd keeps moving through: the false points a jostling crowd records (in the
/// start area, inside the goal) are forgotten as soon as a body passes over them, while a
/// wall's points stay (`docs/extensions.md` §7, measured there).
///
/// Cost: one grid query per robot per cycle over the witnesses (cells of side `r`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct ClearingParams {
    /// How far beyond the detecting robot's cap surface the witness lies, m. Typical: a few
    /// millimetres to a cap radius; default 0.0225, the cap radius: the witness is where the
    /// centre of a robot touching the detecting one would be, so a pusher within ±29° of the
    /// gap covers it at once, while at a wall it lies a cap radius behind the surface and a
    /// gap leaning up to 60° from the wall's normal keeps it there (shallower witnesses lose
    /// wall points under latency: `docs/extensions.md` §7).
    pub depth: Real,
}

impl Default for ClearingParams {
    fn default() -> Self {
        ClearingParams { depth: 0.0225 }
    }
}

impl ClearingParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("detector.clearing.depth", self.depth, self.depth >= 0.0, ">= 0 m")
    }

    /// The witness of a gap detection by a robot with body centre `body` and cap radius
    /// `radius`, commanded `cmd` and observed moving at `observed`: `None` when neither the gap
    /// nor the command has a direction.
    #[inline]
    pub fn witness(&self, body: Vector, radius: Real, cmd: Vector, observed: Vector) -> Option<Vector> {
        let gap = cmd - observed;
        let (ng, nc) = (sqrt(gap.norm_squared()), sqrt(cmd.norm_squared()));
        let u = if ng > 1e-6 {
            gap / ng
        } else if nc > 1e-6 {
            cmd / nc
        } else {
            return None;
        };
        Some(body + u * (radius + self.depth))
    }
}

/// Extension: detection of a robot that hovers in a local minimum of the potential.
///
/// **What.** A robot that is still (‖v'_i‖ below `speed`) while it is farther than
/// `free_radius` from its target accumulates `S_i ← max(0, S_i + 1 − ‖v'_i‖/speed)` per cycle;
/// when `S_i ≥ cycles` its effective centre is recorded as a (virtual) collision point and
/// `S_i ← 0`.
///
/// **Why.** The detector of eq. 12 only sees a robot that is *commanded* to move and does not:
/// a robot held still by balanced forces (f_pos against f_obs, e.g. in front of a line of
/// points, or a swarm hovering in the mouth of a pocket whose arms it slid along without
/// stalling) commands ≈ 0 and is never detected again. This is the classic local minimum of
/// potential-field navigation; recording a point where the robot hovers ("virtual obstacle",
/// local-minimum filling) raises the minimum until the swarm flows out of it. Near the target
/// a still robot is the goal state, so nothing is recorded within `free_radius`.
///
/// Cost: O(1) per robot per step; it is what solves the Pocket maze (`docs/extensions.md` §2,
/// measured in its Table I ablation, row "− stagnation"). On by default in
/// [`crate::sph::SphParams::default`], off in [`DetectorParams::default`] and
/// [`crate::sph::SphParams::paper`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct StagnationParams {
    /// Speed below which a robot counts as still, m/s. Typical 0.15–0.5 V_max; default 0.1 =
    /// V_max / 2 (0.06 = ζ V_max until free-space clearing removed the crowd's false gap
    /// points, which had filled pockets in its stead; measured in `docs/extensions.md` §7).
    pub speed: Real,
    /// Still cycles (Δt each) before a point is recorded. Typical 5–30; default 10 (1 s).
    pub cycles: Real,
    /// No stagnation is recorded within this distance of the robot's target, m. Typical: the
    /// goal tolerance plus a robot radius; default 0.2.
    pub free_radius: Real,
    /// Record only where the obstacle term acts: a stagnation point is kept only if the robot's
    /// f_obs of the previous cycle was non-zero (a collision point within its support and goal
    /// horizon). Default true.
    ///
    /// Why: a still robot with no obstacle term on it is held by its neighbours alone (a crowd
    /// in free space, robots with their own targets blocking each other as in pattern
    /// formation). That minimum is not an obstacle's, and a virtual point there is a phantom
    /// obstacle; without the gate such robots add a point every `cycles` for as long as they
    /// are held. Minima the obstacle term creates (the swarm in the Pocket maze's mouth, in
    /// front of a line of points) are unaffected (`docs/extensions.md` §2, measured there).
    pub near_points_only: bool,
    /// Record only where the points hold the robot: a stagnation point is kept only if the
    /// part of the last cycle's f_obs against the goal term f_pos is at least this fraction
    /// of ‖f_pos‖ (dimensionless; `None`: any non-zero f_obs passes `near_points_only`).
    /// Default 0.5: the points cancel at least half of the goal pull.
    ///
    /// Why: in a crowd packed round its goal the robots are held by their neighbours (f_pos
    /// against f_sph and f_rep), and a few points nearby give every one of them a small f_obs;
    /// without this test each records a virtual point per `cycles` and the crowd fills its own
    /// goal with them. A minimum the points make is one where f_obs balances f_pos.
    pub held_by_points: Option<Real>,
    /// With one goal for the whole swarm, the free radius grows to the radius of the disc the
    /// swarm covers at its rest density plus this margin, m: `max(free_radius, √(N m / (π ρ0))
    /// + margin)` for N robots of mass m at rest density ρ0 (`None`: `free_radius` alone).
    ///
    /// Why: a swarm settled round its goal is a disc of that radius, and its outer robots are
    /// still and far from the goal point by construction; with a fixed free radius every robot
    /// beyond it records virtual points, and a crowd of a thousand fills its own goal with them.
    /// Default 0.05 m (about a cap diameter): up to 16 robots at the default ρ0 = 288 m⁻²
    /// (0.133 + 0.05 m) the radius stays `free_radius`; 1,000 robots get 1.10 m.
    pub crowd_margin: Option<Real>,
}

impl Default for StagnationParams {
    fn default() -> Self {
        StagnationParams {
            speed: 0.1,
            cycles: 10.0,
            free_radius: 0.2,
            near_points_only: true,
            held_by_points: Some(0.5),
            crowd_margin: Some(0.05),
        }
    }
}

impl StagnationParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("detector.stagnation.speed", self.speed, self.speed > 0.0, "> 0 m/s")?;
        check("detector.stagnation.cycles", self.cycles, self.cycles > 0.0, "> 0")?;
        check("detector.stagnation.free_radius", self.free_radius, self.free_radius >= 0.0, ">= 0 m")?;
        if let Some(h) = self.held_by_points {
            check("detector.stagnation.held_by_points", h, (0.0..=1.0).contains(&h), "in [0, 1]")?;
        }
        if let Some(m) = self.crowd_margin {
            check("detector.stagnation.crowd_margin", m, m >= 0.0, ">= 0 m")?;
        }
        Ok(())
    }

    /// The free radius for `n` robots of mass `mass` at rest density `rest_density`
    /// ([`StagnationParams::crowd_margin`]); `single_target` is whether the swarm has one goal.
    pub fn free_radius_for(&self, n: usize, mass: Real, rest_density: Real, single_target: bool) -> Real {
        match self.crowd_margin {
            Some(margin) if single_target && rest_density > 0.0 => {
                let disc = sqrt(n as Real * mass / (crate::math::PI * rest_density));
                self.free_radius.max(disc + margin)
            }
            _ => self.free_radius,
        }
    }

    /// Whether a robot whose last obstacle term was `f_obs` and last goal term `f_pos` may
    /// record a stagnation point ([`StagnationParams::near_points_only`],
    /// [`StagnationParams::held_by_points`]).
    #[inline(always)]
    pub fn gate(&self, f_obs: Vector, f_pos: Vector) -> bool {
        if self.near_points_only && f_obs == Vector::zeros() {
            return false;
        }
        match self.held_by_points {
            Some(frac) => -f_obs.dot(&f_pos) >= frac * f_pos.norm_squared(),
            None => true,
        }
    }
}

/// One stagnation update (see [`StagnationParams`]) for a robot with observed velocity
/// `v_obs` at distance `d_goal` from its target, with the free radius `free_radius`
/// ([`StagnationParams::free_radius_for`]). Returns whether a point is to be recorded.
#[inline(always)]
pub fn update_stagnation(
    p: &StagnationParams,
    s: &mut DetectorState,
    v_obs: Vector,
    d_goal: Real,
    free_radius: Real,
) -> bool {
    if d_goal <= free_radius {
        s.stagnation = 0.0;
        return false;
    }
    s.stagnation += 1.0 - sqrt(v_obs.norm_squared()) / p.speed;
    if s.stagnation < 0.0 {
        s.stagnation = 0.0;
    }
    if s.stagnation >= p.cycles {
        s.stagnation = 0.0;
        true
    } else {
        false
    }
}

impl Default for DetectorParams {
    fn default() -> Self {
        DetectorParams {
            enabled: true,
            threshold: 2.0,
            zeta: 0.3,
            clamp: true,
            gap: GapMeasure::Speed,
            command: DetectorCommand::Saturated,
            placement: PointPlacement::RobotCentre,
            jam_guard: None,
            stagnation: None,
            clearing: None,
        }
    }
}

impl DetectorParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("detector.threshold", self.threshold, self.threshold > 0.0, "> 0")?;
        check("detector.zeta", self.zeta, (0.0..1.0).contains(&self.zeta), "in [0, 1)")?;
        if let PointPlacement::Ahead { ahead } = self.placement {
            check("detector.placement.ahead", ahead, ahead >= 0.0, ">= 0 m")?;
        }
        if let Some(g) = self.jam_guard {
            check("detector.jam_guard", g, g > 0.0, "> 0 m")?;
        }
        if let Some(st) = &self.stagnation {
            st.validate()?;
        }
        if let Some(c) = &self.clearing {
            c.validate()?;
        }
        Ok(())
    }

    /// Cycles until a robot that commands V_max but does not move is detected:
    /// ⌈I_thr / (1 − ζ)⌉.
    pub fn stall_cycles(&self) -> u32 {
        let c = self.threshold / (1.0 - self.zeta);
        let f = c as u32;
        if (f as Real) < c { f + 1 } else { f }
    }
}

/// The link rule moved to [`crate::link_rule`] (one module for the compensation and the
/// tolerance); these names keep working.
pub use crate::link_rule::{LINK_THRESHOLD, LINK_ZETA_RANGE, link_tolerance};

/// Bounds on the shared memory of collision points.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct MemoryParams {
    /// Merge radius, m: a new point closer than this to a stored one is not stored (the
    /// stored one already represents it). `None` (the paper): every point is kept. Typical
    /// 0.005–0.02. With a merge radius ε the stored points are ε apart, so a bounded field
    /// holds a bounded number of points.
    pub merge_radius: Option<Real>,
    /// Hard cap on the number of points; the oldest is dropped when full. `None`: no cap.
    pub max_points: Option<usize>,
}

impl MemoryParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        if let Some(r) = self.merge_radius {
            check("memory.merge_radius", r, r > 0.0, "> 0 m")?;
        }
        if self.max_points == Some(0) {
            return Err(CoreError::invalid("memory.max_points", 0.0, ">= 1"));
        }
        Ok(())
    }
}

/// The swarm's shared list of collision points (eq. 13 sums over all of them for every
/// robot).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CollisionMemory {
    points: Vec<Vector>,
    /// The witness of each point ([`ClearingParams`]), `None` for a point that is never
    /// cleared.
    witnesses: Vec<Option<Vector>>,
    /// How many of `witnesses` are `Some`.
    witnessed: usize,
    params: MemoryParams,
    /// Bumped whenever the point set changes.
    revision: u64,
}

impl CollisionMemory {
    /// An empty memory.
    pub fn new(params: MemoryParams) -> Self {
        CollisionMemory { points: Vec::new(), witnesses: Vec::new(), witnessed: 0, params, revision: 0 }
    }

    /// Store a point (subject to merging and the cap). Returns whether it was stored.
    pub fn insert(&mut self, c: Vector) -> bool {
        self.insert_witnessed(c, None)
    }

    /// Store a point with the witness that clears it ([`ClearingParams`]; `None`: never
    /// cleared), subject to merging and the cap. Returns whether it was stored.
    pub fn insert_witnessed(&mut self, c: Vector, witness: Option<Vector>) -> bool {
        if let Some(r) = self.params.merge_radius {
            let r2 = r * r;
            if self.points.iter().any(|p| (p - c).norm_squared() < r2) {
                return false;
            }
        }
        if let Some(cap) = self.params.max_points
            && self.points.len() >= cap
        {
            self.points.remove(0);
            if self.witnesses.remove(0).is_some() {
                self.witnessed -= 1;
            }
        }
        self.points.push(c);
        self.witnesses.push(witness);
        self.witnessed += usize::from(witness.is_some());
        self.revision += 1;
        true
    }

    /// The witness of each point, in the order of [`CollisionMemory::points`].
    pub fn witnesses(&self) -> &[Option<Vector>] {
        &self.witnesses
    }

    /// How many points have a witness.
    pub fn witnessed(&self) -> usize {
        self.witnessed
    }

    /// Forget the points `i` with `forget[i]` (a slice as long as the point list), keeping the
    /// order of the rest. Returns how many were forgotten.
    ///
    /// # Panics
    /// If `forget` is not as long as the point list.
    pub fn forget(&mut self, forget: &[bool]) -> usize {
        assert_eq!(forget.len(), self.points.len(), "one flag per point");
        let before = self.points.len();
        let mut k = 0;
        self.points.retain(|_| {
            k += 1;
            !forget[k - 1]
        });
        let mut k = 0;
        self.witnesses.retain(|_| {
            k += 1;
            !forget[k - 1]
        });
        let gone = before - self.points.len();
        if gone > 0 {
            self.witnessed = self.witnesses.iter().filter(|w| w.is_some()).count();
            self.revision += 1;
        }
        gone
    }

    /// The stored points, oldest first, m.
    pub fn points(&self) -> &[Vector] {
        &self.points
    }

    /// A counter that changes whenever the point set does.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Forget every point.
    pub fn clear(&mut self) {
        self.points.clear();
        self.witnesses.clear();
        self.witnessed = 0;
        self.revision += 1;
    }
}

/// Per-robot detector state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DetectorState {
    /// The collision integral I_i.
    pub integral: Real,
    /// The effective centre at the previous cycle (`None` before the first cycle, or after the
    /// robot was inactive).
    pub prev_q: Option<Vector>,
    /// The command compared with the motion of the coming cycle, m/s.
    pub prev_cmd: Vector,
    /// The stagnation integral S_i ([`StagnationParams`]), cycles.
    pub stagnation: Real,
}

/// One detector update for one robot. Returns the observed velocity v' (zero on the first
/// cycle) and whether the threshold was crossed (the caller records the point and may veto
/// it with the jam guard).
#[inline(always)]
pub fn update(p: &DetectorParams, s: &mut DetectorState, q: Vector, dt: Real, v_max: Real) -> (Vector, bool) {
    let Some(prev) = s.prev_q else {
        s.prev_q = Some(q);
        return (Vector::zeros(), false);
    };
    let v_obs = (q - prev) / dt;
    s.prev_q = Some(q);
    if !p.enabled {
        return (v_obs, false);
    }
    let gap = match p.gap {
        GapMeasure::Speed => (sqrt(s.prev_cmd.norm_squared()) - sqrt(v_obs.norm_squared())).abs(),
        GapMeasure::Velocity => sqrt((s.prev_cmd - v_obs).norm_squared()),
    };
    s.integral += gap / v_max - p.zeta;
    if p.clamp && s.integral < 0.0 {
        s.integral = 0.0;
    }
    if s.integral >= p.threshold {
        s.integral = 0.0;
        (v_obs, true)
    } else {
        (v_obs, false)
    }
}

/// Where to record a detection made by a robot with effective centre `q` and last command
/// `cmd`.
#[inline]
pub fn place(p: &DetectorParams, q: Vector, cmd: Vector) -> Vector {
    match p.placement {
        PointPlacement::RobotCentre => q,
        PointPlacement::Ahead { ahead } => {
            let n = sqrt(cmd.norm_squared());
            if n > 1e-6 { q + cmd * (ahead / n) } else { q }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stalled_robot_detected_after_expected_cycles() {
        for &(thr, zeta) in &[(2.0, 0.3), (1.0, 0.1), (5.0, 0.5), (3.0, 0.0)] {
            let p = DetectorParams { threshold: thr, zeta, ..Default::default() };
            let mut s = DetectorState::default();
            let q = Vector::new(0.3, 0.3);
            update(&p, &mut s, q, 0.1, 0.2);
            let mut hit = None;
            for k in 1..=100u32 {
                s.prev_cmd = Vector::new(0.2, 0.0);
                if update(&p, &mut s, q, 0.1, 0.2).1 {
                    hit = Some(k);
                    break;
                }
            }
            assert_eq!(hit, Some(p.stall_cycles()), "I_thr={thr} ζ={zeta}");
        }
    }

    #[test]
    fn tracking_error_below_zeta_never_detected() {
        let p = DetectorParams::default();
        let mut s = DetectorState::default();
        let mut q = Vector::new(0.0, 0.0);
        update(&p, &mut s, q, 0.1, 0.2);
        for k in 0..10_000 {
            let cmd = Vector::new(0.2, 0.0);
            s.prev_cmd = cmd;
            // Moves at a speed that lags by 0.29·V_max (just under ζ), alternating sign.
            let err: Real = if k % 2 == 0 { 0.29 } else { -0.29 } * 0.2;
            q += Vector::new(0.2 - err.abs(), 0.0) * 0.1;
            let (v, hit) = update(&p, &mut s, q, 0.1, 0.2);
            assert!(!hit, "false detection at cycle {k}");
            assert!((v.x - (0.2 - err.abs())).abs() < 1e-3);
        }
    }

    #[test]
    fn velocity_gap_sees_slides_speed_gap_does_not() {
        let speed = DetectorParams::default();
        let vel = DetectorParams { gap: GapMeasure::Velocity, ..Default::default() };
        for (p, expect) in [(speed, false), (vel, true)] {
            let mut s = DetectorState::default();
            let mut q = Vector::zeros();
            update(&p, &mut s, q, 0.1, 0.2);
            let mut hit = false;
            for _ in 0..20 {
                // Commanded diagonally into a wall along x; slides along it at the same speed.
                s.prev_cmd = Vector::new(0.1414, 0.1414);
                q += Vector::new(0.2, 0.0) * 0.1;
                hit |= update(&p, &mut s, q, 0.1, 0.2).1;
            }
            assert_eq!(hit, expect, "{:?}", p.gap);
        }
    }

    #[test]
    fn unclamped_integral_goes_negative_and_misses_later_stalls() {
        let p = DetectorParams { clamp: false, ..Default::default() };
        let mut s = DetectorState::default();
        let mut q = Vector::zeros();
        update(&p, &mut s, q, 0.1, 0.2);
        for _ in 0..100 {
            s.prev_cmd = Vector::new(0.2, 0.0);
            q += Vector::new(0.02, 0.0);
            update(&p, &mut s, q, 0.1, 0.2);
        }
        assert!(s.integral < -20.0);
        for _ in 0..10 {
            s.prev_cmd = Vector::new(0.2, 0.0);
            assert!(!update(&p, &mut s, q, 0.1, 0.2).1);
        }
    }

    #[test]
    fn memory_merges_and_caps() {
        let mut m = CollisionMemory::new(MemoryParams { merge_radius: Some(0.01), max_points: Some(3) });
        assert!(m.insert(Vector::new(0.0, 0.0)));
        assert!(!m.insert(Vector::new(0.005, 0.0)));
        assert!(m.insert(Vector::new(0.02, 0.0)));
        assert!(m.insert(Vector::new(0.04, 0.0)));
        assert!(m.insert(Vector::new(0.06, 0.0)));
        assert_eq!(m.points().len(), 3);
        assert_eq!(m.points()[0], Vector::new(0.02, 0.0));
        let mut free = CollisionMemory::new(MemoryParams::default());
        for _ in 0..5 {
            free.insert(Vector::zeros());
        }
        assert_eq!(free.points().len(), 5);
    }

    #[test]
    fn placement_ahead() {
        let p = DetectorParams { placement: PointPlacement::Ahead { ahead: 0.02 }, ..Default::default() };
        let c = place(&p, Vector::new(1.0, 1.0), Vector::new(0.0, 0.2));
        assert!((c - Vector::new(1.0, 1.02)).norm() < 1e-6);
        assert_eq!(place(&p, Vector::new(1.0, 1.0), Vector::zeros()), Vector::new(1.0, 1.0));
    }

    #[test]
    fn validation_names_fields() {
        let e = DetectorParams { zeta: 1.5, ..Default::default() }.validate().unwrap_err();
        assert!(matches!(e, CoreError::InvalidParameter { field: "detector.zeta", .. }));
        let e = DetectorParams { threshold: Real::NAN, ..Default::default() }.validate().unwrap_err();
        assert!(matches!(e, CoreError::InvalidParameter { field: "detector.threshold", .. }));
    }
}
