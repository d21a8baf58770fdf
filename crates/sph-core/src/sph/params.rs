//! The parameters of the SPH controller: [`SphParams`], its validation, the paper's and the
//! project's sets, and the reference densities the defaults are derived from.

use alloc::vec::Vec;

use crate::detector::{ClearingParams, DetectorParams, GapMeasure, MemoryParams, StagnationParams};
use crate::error::{CoreError, check};
use crate::kernel::{CutoffRule, Kernel};
use crate::kinematics::DiffDrive;
use crate::math::Real;

use super::options::{NeighborSearch, SphOptions};
use super::route::RouteParams;

/// Extension: a tangential term that makes a robot follow the obstacles it has inferred.
///
/// **What.** While a robot is *engaged* it gets `f_circ = β · max(0, −f̂_obs·ĝ) · R_s(f_obs)`,
/// where ĝ is the unit vector to its target and R_s the quarter turn of its handedness s
/// (clockwise for s = +1). A robot engages on a cycle whose f_obs opposes its goal pull
/// (f_obs·ĝ < 0), and takes its handedness then: clockwise, or with `choose_side` the turn
/// whose tangent leans towards the target. It keeps it until f_obs has not opposed the goal for
/// `release` cycles.
///
/// **Why.** Where the points' repulsion opposes the goal pull (in front of a wall, at the back
/// of a pocket) the two balance and the robot hovers in a local minimum; a tangential push
/// makes it slide along the inferred wall, round the wall's end or out of the pocket's mouth,
/// as a wall-following robot does. Keeping the handedness is what takes a robot out of a
/// pocket: on the inside of a pocket's arm, the tangent that leans towards the target leads
/// back in.
///
/// Off by default ([`SphParams::circulation`] `None`): it shortens the paper's fields (the
/// Pocket maze to a third of the time) but loses successes on the generated fields, where
/// circulating crowds keep recording points (`docs/extensions.md` §5.3, measured there).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct CirculationParams {
    /// Gain β, dimensionless (the tangent's magnitude as a fraction of ‖f_obs‖ when f_obs
    /// opposes the goal head-on). Default 1.
    pub gain: Real,
    /// Take the handedness that leans towards the target when a robot engages (`true`), or
    /// clockwise for every robot (`false`). Default true.
    pub choose_side: bool,
    /// Cycles without an opposing f_obs after which a robot releases its handedness. Default
    /// 10 (1 s at Δt = 0.1 s).
    pub release: u32,
    /// Engage only on a cycle in which the robot itself records a point (it met the obstacle,
    /// or hovers), not merely because points nearby oppose its goal. Default false.
    pub on_detection: bool,
}

impl Default for CirculationParams {
    fn default() -> Self {
        CirculationParams { gain: 1.0, choose_side: true, release: 10, on_detection: false }
    }
}

impl CirculationParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("circulation.gain", self.gain, self.gain >= 0.0, ">= 0")
    }
}

/// Extension: how a robot settles on its *own* target (per-robot targets only: a formation).
///
/// **What.** With [`Targets::PerRobot`](crate::controller::Targets::PerRobot):
/// - with `body_reference`, the position term steers the robot's body centre onto its target,
///   `f_pos = K_p (q_ref − b_i) − K_d v_i`, instead of its effective centre (which sits
///   [`DiffDrive::offset`] ahead of the body, 12.5 mm for a toio: half a robot radius);
/// - within `fade_radius` R of its target (distance d, from the same reference point), the
///   robot's swarm terms f_sph and f_rep are scaled by `d / R`, and with `fade_obstacles` its
///   obstacle term f_obs by `(d / R)²`, and by `d / obstacle_release` more within
///   `obstacle_release` of the target;
/// - farther than `stop_radius` from its target, its velocity state is at least `min_speed`
///   (the slowest the drive moves at).
///
/// **Why.** A target is where the robot's *body* should stand, and a shape's targets sit
/// apart from each other (about a robot diameter or more): at that spacing the wide kernel's
/// pressure, viscosity and eq. 6 still act, and the position spring balances them a few
/// centimetres short of the target, the whole shape drawn inwards (docs/formation.md). Fading
/// them near the target leaves the spring alone there; far from it the swarm still flows as
/// one. Collisions between robots on their targets are left to the bodies (targets are at
/// least a robot diameter apart). The points a crowd records round its shape (robots jostled
/// into place, a target against an obstacle) would likewise hold a robot off a target it has
/// nearly reached; faded, they still keep robots off the obstacles on the way. With one goal
/// for the swarm, nothing changes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SettleParams {
    /// Steer the body centre, not the effective centre, onto the target. Default true.
    pub body_reference: bool,
    /// Fade radius R, m: the swarm terms fall linearly to zero over the last R before the
    /// target. Default 0.5 m, the kernel support κh of the default set (rescale it with h).
    /// The spring wins inside the fade only if `‖f_sph + f_rep‖ < K_p R`, and the swarm terms
    /// of a spread-out shape reach about 1 m/s² (the saturated negative pressure), so R must be
    /// of the order of 1/K_p m: 0.1 m left the shapes a few centimetres short
    /// (docs/formation.md, "Settling on the targets").
    pub fade_radius: Real,
    /// Fade the obstacle term f_obs over the same radius, as `(d / R)²`: sooner than the swarm
    /// terms, so that a robot whose target lies against an obstacle is not held by its points
    /// on its neighbours' targets. Default true (docs/formation.md, "Settling on the targets").
    pub fade_obstacles: bool,
    /// Release radius of f_obs, m: within this distance d of its target, a robot's faded
    /// f_obs is scaled by `d / obstacle_release` more, to zero on the target. Default 0.05 m,
    /// about a robot diameter (0.045 m): that close, the points holding a robot off are the
    /// ones recorded at its own target (robots that stood there, the obstacle its target lies
    /// against), and a robot pressed a few centimetres off a target beside an obstacle stayed
    /// there (docs/formation.md, "Settling on the targets"). 0 switches it off. Only with
    /// `fade_obstacles`.
    pub obstacle_release: Real,
    /// The slowest approach, m/s: farther than `stop_radius` from its target, a robot's
    /// velocity state is raised to at least this speed (its direction kept). Default
    /// [`crate::kinematics::TOIO_DEAD_ZONE_SPEED`] (0.0225 m/s): a toio's wheels do not turn
    /// below it, so the spring's last centimetres (about `K_p d / K_d`, 0.03 m/s at 2 cm) were
    /// lost in the dead zone and the robots stopped short. 0 switches it off.
    pub min_speed: Real,
    /// Where a robot may stop, m: within this distance of its target the slowest approach
    /// does not apply. Default 0.005 m, under a quarter of the default tolerance (0.0225 m).
    pub stop_radius: Real,
}

impl Default for SettleParams {
    fn default() -> Self {
        SettleParams {
            body_reference: true,
            fade_radius: 0.5,
            fade_obstacles: true,
            obstacle_release: 0.05,
            min_speed: crate::kinematics::TOIO_DEAD_ZONE_SPEED,
            stop_radius: 0.005,
        }
    }
}

impl SettleParams {
    /// Reject non-finite or out-of-range values, naming the field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("settle.fade_radius", self.fade_radius, self.fade_radius >= 0.0, ">= 0 m")?;
        check("settle.obstacle_release", self.obstacle_release, self.obstacle_release >= 0.0, ">= 0 m")?;
        check("settle.min_speed", self.min_speed, self.min_speed >= 0.0, ">= 0 m/s")?;
        check("settle.stop_radius", self.stop_radius, self.stop_radius >= 0.0, ">= 0 m")
    }

    /// The weight of the swarm terms at distance `d` (m) from the robot's own target.
    #[inline(always)]
    pub fn weight(&self, d: Real) -> Real {
        if d >= self.fade_radius { 1.0 } else { d / self.fade_radius }
    }

    /// The weight of the obstacle term at distance `d` (m) from the robot's own target:
    /// `weight(d)²`, times `d / obstacle_release` within the release radius (1 without
    /// `fade_obstacles`).
    #[inline(always)]
    pub fn obstacle_weight(&self, d: Real) -> Real {
        if !self.fade_obstacles {
            return 1.0;
        }
        let w = self.weight(d);
        let release = if d >= self.obstacle_release { 1.0 } else { d / self.obstacle_release };
        w * w * release
    }
}

/// Parameters of the SPH controller. Units are SI with the particle mass `m` as the mass unit
/// (in 2-D, ρ is then in m⁻²; only μ/m matters for the dynamics, so `m = 1` is a free choice).
///
/// The paper reports none of its gains. The defaults are *set B*, the one parameter set of the
/// project's prototype study (defined, value by value, in docs/paper-notes.md §1.4; the study
/// in §1.5), chosen because the smaller kernel of the
/// dimensional analysis (h = 0.06 m) fails the Barricade: a wide kernel makes a line of
/// collision points act as one source, so the swarm flows round it.
///
/// [`SphParams::default`] switches on the extensions that [`SphParams::paper`] leaves off
/// (`docs/extensions.md`): slide detection ([`crate::detector::GapMeasure::Velocity`]), the
/// jam guard ([`DetectorParams::jam_guard`], 0.075 m), the stagnation detector
/// ([`crate::detector::StagnationParams`]), free-space clearing
/// ([`crate::detector::ClearingParams`]), the goal horizon ([`SphParams::goal_horizon`]) and
/// the crowd-weighted repulsion ([`SphParams::repulsion_density`]) and, for per-robot targets,
/// settling on them ([`SphParams::settle`]). The gains are the same in both.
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
    /// (set B; 0.30 of the (h/0.06)² rescaling of the h = 0.06 value 1.3e-3, which K_obs
    /// follows: docs/paper-notes.md §1.4).
    pub k_rep: Real,
    /// Extension (not in the paper): crowd-weighted repulsion with reference density ρ_r,
    /// m⁻². Each pair's term of eq. 6 is weighted by `min(1, ρ_r · ½(m/ρ_i + m/ρ_j))²`: full
    /// weight while the neighbourhood is no denser than ρ_r, falling as the square of the
    /// excess beyond it.
    ///
    /// Why: eq. 6 summed over the wide kernel grows with the robot count on a cluster's rim
    /// while the pressure cohesion falls as 1/count, so 16 or more robots settle wider than
    /// the goal disc; the squared weight makes both fall alike (`docs/extensions.md` §4).
    /// Default 39 m⁻², the kernel density at the centre of the paper's eight robots packed at
    /// 0.05 m ([`crowd_density`]): the paper's swarm keeps eq. 6 as written. `None` (the
    /// paper): weight 1.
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
    /// Extension (not in the paper): the goal horizon δ, m. A collision point's term in
    /// eq. 13 is weighted by `clamp((‖q_ref − q_i‖ + δ − ‖c_k − q_i‖)/δ, 0, 1)`: full weight
    /// up to the robot's goal distance, fading to zero over δ beyond it.
    ///
    /// Why: a point farther than the goal is not in the way to it, but with the wide kernel it
    /// would keep repelling the swarm from the goal (`docs/extensions.md` §3, measured there
    /// and in its Table I ablation). `None` (the paper): every point has full weight. Typical
    /// 0.02–0.1; default 0.05 (about a cap diameter).
    pub goal_horizon: Option<Real>,
    /// Extension (not in the paper): circulation round the inferred obstacles, see
    /// [`CirculationParams`]. `None` (the paper): no tangential term.
    pub circulation: Option<CirculationParams>,
    /// Extension (not in the paper): how a robot settles on its own target with per-robot
    /// targets, see [`SettleParams`]. `None` (the paper): as with one goal.
    pub settle: Option<SettleParams>,
    /// Extension (not in the paper): the goal pull routed round the inferred walls, see
    /// [`RouteParams`]. `None` (the paper): the straight pull of eq. 7.
    pub route: Option<RouteParams>,
    /// Regulariser of the 1/r of eq. 6, m: r ← max(r, r_min). Default 0.001 (docs/paper-notes.md §6
    /// item 7).
    pub r_min_rep: Real,
    /// Regulariser of the 1/r of eq. 13, m. Default 0.005 (docs/paper-notes.md §6 item 7).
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
    /// Extension (not in the paper): let a latency compensator overdrive this controller's
    /// wheel targets against the motor lag, so the wheels' mean speed over each period is the
    /// one eq. 15 asks for ([`crate::latency::LatencyParams::overdrive`]; no effect without a
    /// compensator or a motor lag, as under the `ideal` profile). `false` (the paper): the
    /// wheel speeds are sent as they are (`docs/extensions.md` §10).
    pub overdrive: bool,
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
            circulation: None,
            settle: Some(SettleParams::default()),
            route: Some(RouteParams::default()),
            r_min_rep: 0.001,
            r_min_obs: 0.005,
            robot_radius: crate::kinematics::TOIO_CAP_RADIUS,
            detector: DetectorParams {
                gap: GapMeasure::Velocity,
                jam_guard: Some(0.075),
                stagnation: Some(StagnationParams::default()),
                clearing: Some(ClearingParams::default()),
                ..DetectorParams::default()
            },
            memory: MemoryParams::default(),
            options: SphOptions::default(),
            search: NeighborSearch::Grid,
            drive: DiffDrive::TOIO,
            overdrive: true,
        }
    }
}

impl SphParams {
    /// The project's gains with every option at the paper's own reading (docs/paper-notes.md §6): the
    /// reproduction run (`sph-obs-paper`).
    pub fn paper() -> Self {
        SphParams {
            repulsion_density: None,
            h_obs: None,
            max_obs_accel: None,
            goal_horizon: None,
            circulation: None,
            settle: None,
            route: None,
            detector: DetectorParams::default(),
            memory: MemoryParams::default(),
            options: SphOptions::default(),
            overdrive: false,
            ..Self::default()
        }
    }

    /// The plain SPH controller of Pac et al. (paper eq. 8): these parameters with the
    /// detector, and so the obstacle term, switched off, and the wheels sent as they are
    /// (no [`overdrive`](Self::overdrive)).
    pub fn without_detection(mut self) -> Self {
        self.detector.enabled = false;
        self.overdrive = false;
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
        if let Some(c) = &self.circulation {
            c.validate()?;
        }
        if let Some(s) = &self.settle {
            s.validate()?;
        }
        if let Some(r) = &self.route {
            r.validate()?;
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
/// spacing 0.06 this is ≈ 320 (docs/paper-notes.md §1.4).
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
