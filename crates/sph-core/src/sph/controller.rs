//! [`SphController`]: construction, accessors and the [`Controller`] implementation; the
//! step itself is in `step.rs`, `passes.rs` and `obstacle.rs`.

use alloc::vec::Vec;

use crate::controller::{Command, Controller, Observation, check_out};
use crate::detector::{CollisionMemory, DetectorState};
use crate::error::CoreError;
use crate::grid::CellGrid;
use crate::isa::Isa;
use crate::kernel::Kernel;
use crate::kinematics::DiffDrive;
use crate::math::{Real, Vector};

use super::params::SphParams;
use super::route::RouteMap;
use super::scratch::Scratch;
use super::step::StepJob;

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
    /// The circulation term ([`super::CirculationParams`]), m/s²; zero without it.
    pub circulation: Vector,
}

impl ForceTerms {
    /// The total acceleration (eq. 14).
    pub fn total(&self) -> Vector {
        self.sph + self.repulsion + self.position + self.obstacle + self.circulation
    }
}

/// The two force terms of a robot's last step that the next step reads: the stagnation
/// detector's gate and the circulation's engagement.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct PrevTerms {
    /// f_obs (eq. 13), m/s².
    pub(super) obstacle: Vector,
    /// f_pos (eq. 7), m/s².
    pub(super) position: Vector,
}

impl From<&ForceTerms> for PrevTerms {
    fn from(t: &ForceTerms) -> Self {
        PrevTerms { obstacle: t.obstacle, position: t.position }
    }
}

/// The SPH swarm controller; with its detector enabled, the paper's method.
///
/// See the [module documentation](super) for the equations. Construct with
/// [`SphController::new`]; drive it through the [`Controller`] trait.
#[derive(Debug, Clone)]
pub struct SphController {
    /// The parameters, validated.
    pub(super) params: SphParams,
    /// The controller's name (`sph-obs`, `sph`, or the one given to `with_name`).
    pub(super) name: &'static str,
    /// The interaction kernel ([`SphParams::kernel`]).
    pub(super) kernel: Kernel,
    /// The kernel of the obstacle term ([`SphParams::obstacle_kernel`]).
    pub(super) obstacle_kernel: Kernel,
    /// Number of robots.
    pub(super) n: usize,
    /// Controller velocity state v_i of each robot, m/s, robot order.
    pub(super) velocity: Vec<Vector>,
    /// The detector's state (integral, previous centre and command) of each robot.
    pub(super) detector_states: Vec<DetectorState>,
    /// The shared collision-point memory.
    pub(super) memory: CollisionMemory,
    /// The robots' cell grid (side κh), rebuilt every step.
    pub(super) grid: CellGrid,
    /// The collision points' cell grid (side κ h_obs), rebuilt when the memory changes.
    pub(super) point_grid: CellGrid,
    /// Whether the obstacle term queries `point_grid` (more than `POINT_GRID_THRESHOLD`
    /// points) or scans every point.
    pub(super) point_grid_on: bool,
    /// The memory revision that `point_grid` and the scan arrays `Scratch::point_x`/`point_y`
    /// were built for.
    pub(super) points_rev: Option<u64>,
    /// The witnesses' cell grid (side r) of free-space clearing, rebuilt when the memory
    /// changes.
    pub(super) witness_grid: CellGrid,
    /// The memory revision `witness_grid` and `witness_pos` were built for.
    pub(super) witness_rev: Option<u64>,
    /// Every point's witness in memory order (zero for a point without one), m.
    pub(super) witness_pos: Vec<Vector>,
    /// Clearing scratch: which points to forget this step, memory order.
    pub(super) forget: Vec<bool>,
    /// Number of points forgotten by free-space clearing so far.
    pub(super) cleared: u64,
    /// Effective centre q_i of each robot this step (eq. 15), m.
    pub(super) centres: Vec<Vector>,
    /// ‖q_ref − q_i‖ of every robot this step, m (with the detector on: the stagnation
    /// detector's and the goal horizon's distance, computed once).
    pub(super) goal_distance: Vec<Real>,
    /// (sin θ, cos θ) of every robot's heading this step.
    pub(super) heading_sin_cos: Vec<(Real, Real)>,
    /// Observed velocity v'_i of each robot this step (eq. 11), m/s.
    pub(super) observed_velocity: Vec<Vector>,
    /// Detections of this step per robot: bit flags `HIT_*`.
    pub(super) hits: Vec<u8>,
    /// Circulation state of each robot: handedness (+1 clockwise, −1 counter-clockwise, 0 not
    /// engaged) and the cycles since its f_obs last opposed the goal.
    pub(super) circulation: Vec<(i8, u32)>,
    /// Number of detections so far.
    pub(super) detections: u64,
    /// Per-step arrays in slot order.
    pub(super) scratch: Scratch,
    /// f_obs and f_pos of each robot in the last step, robot order.
    pub(super) prev: Vec<PrevTerms>,
    /// Whether the step keeps every force term of every robot
    /// ([`SphController::record_force_terms`]).
    pub(super) record_terms: bool,
    /// The force terms of each robot in the last step, robot order (empty unless recorded).
    pub(super) terms: Vec<ForceTerms>,
    /// The instruction-set level the step runs on ([`Isa::detect`] unless set).
    pub(super) isa: Isa,
    /// The shared distance field of [`super::RouteParams`] (empty without it).
    pub(super) route: RouteMap,
    /// Per-robot targets: the field of each robot's own target (robot order; empty unless
    /// [`super::RouteParams::per_robot`] routes a formation).
    pub(super) route_per: Vec<RouteMap>,
    /// Whether `routes` came from the per-robot fields this step (their robots keep their
    /// cohesion).
    pub(super) routed_per_robot: bool,
    /// The points the per-robot fields draw ([`super::route`]'s `walls`), and the memory
    /// revision they were taken at.
    pub(super) route_walls: (Option<u64>, Vec<Vector>),
    /// Scratch grid for `route_walls`.
    pub(super) route_walls_grid: crate::grid::CellGrid,
    /// What the routing field said to each robot this step (robot order; empty without it).
    pub(super) routes: Vec<Option<super::route::Steer>>,
    /// The sectors of f_obs this step ([`super::RouteParams::sectors`]; 0: the sum of eq. 13).
    pub(super) sectors: u32,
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
            obstacle_kernel: params.obstacle_kernel(),
            n,
            velocity: Vec::new(),
            detector_states: Vec::new(),
            memory: CollisionMemory::new(params.memory),
            grid: CellGrid::new(),
            point_grid: CellGrid::new(),
            point_grid_on: false,
            points_rev: None,
            witness_grid: CellGrid::new(),
            witness_rev: None,
            witness_pos: Vec::new(),
            forget: Vec::new(),
            cleared: 0,
            centres: Vec::new(),
            goal_distance: Vec::new(),
            heading_sin_cos: Vec::new(),
            observed_velocity: Vec::new(),
            hits: Vec::new(),
            circulation: Vec::new(),
            detections: 0,
            scratch: Scratch::default(),
            prev: Vec::new(),
            record_terms: false,
            terms: Vec::new(),
            isa: Isa::detect(),
            route: RouteMap::default(),
            route_per: Vec::new(),
            routed_per_robot: false,
            route_walls: (None, Vec::new()),
            route_walls_grid: crate::grid::CellGrid::new(),
            routes: Vec::new(),
            sectors: 0,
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
        &self.velocity
    }

    /// The observed velocities v'_i of the last step (eq. 11), m/s.
    pub fn observed_velocities(&self) -> &[Vector] {
        &self.observed_velocity
    }

    /// The effective centres of the last step, m.
    pub fn effective_centres(&self) -> &[Vector] {
        &self.centres
    }

    /// The collision integrals I_i.
    pub fn integrals(&self) -> impl Iterator<Item = Real> + '_ {
        self.detector_states.iter().map(|d| d.integral)
    }

    /// Number of detections so far (including merged ones that added no point).
    pub fn detections(&self) -> u64 {
        self.detections
    }

    /// The shared memory of collision points (points, witnesses, revision).
    pub fn memory(&self) -> &CollisionMemory {
        &self.memory
    }

    /// Number of points forgotten so far by free-space clearing
    /// ([`crate::detector::ClearingParams`]).
    pub fn cleared_points(&self) -> u64 {
        self.cleared
    }

    /// Number of times the routing field ([`super::RouteParams`]) was rebuilt so far.
    pub fn route_builds(&self) -> u64 {
        self.route.builds()
    }

    /// The unit direction robot `i`'s eq. 7 pull took in the last step where the routing field
    /// ([`super::RouteParams`]) routed it round the inferred walls; `None` where its pull went
    /// straight to the goal (or `i` is out of range).
    pub fn route_pull(&self, i: usize) -> Option<Vector> {
        self.routes.get(i).copied().flatten().map(|s| s.dir)
    }

    /// Keep every force term of every robot from now on (`true`), for
    /// [`SphController::force_terms`], or stop keeping them (`false`, the default: 48 bytes a
    /// robot that a large swarm need not spend). Starting to record clears the terms kept so
    /// far; they fill in with the next step.
    pub fn record_force_terms(&mut self, on: bool) {
        self.record_terms = on;
        self.terms.clear();
        if on {
            self.terms.resize(self.n, ForceTerms::default());
        } else {
            self.terms.shrink_to_fit();
        }
    }

    /// The force terms of every robot in the last step (original order; zero before the first
    /// step and for a robot left out); `None` unless [`SphController::record_force_terms`]
    /// turned recording on.
    ///
    /// ```
    /// use sph_core::prelude::*;
    /// let mut c = SphController::new(SphParams::default(), 1)?;
    /// assert!(c.force_terms().is_none());
    /// c.record_force_terms(true);
    /// let robots = [RobotObservation::new(Vector::new(0.0, 0.0), 0.0)];
    /// let mut out = [Command::default()];
    /// c.step(&Observation::new(&robots, Targets::Single(Vector::new(1.0, 0.0))), &mut out)?;
    /// let pull = c.force_terms().map(|t| t[0].position.x);
    /// assert!(pull.is_some_and(|x| x > 0.0)); // f_pos pulls towards the goal
    /// # Ok::<(), sph_core::error::CoreError>(())
    /// ```
    pub fn force_terms(&self) -> Option<&[ForceTerms]> {
        self.record_terms.then_some(&self.terms[..])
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
        self.velocity.copy_from_slice(v);
        Ok(())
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

    fn accepts_overdrive(&self) -> bool {
        self.params.overdrive
    }

    fn reset(&mut self) {
        let n = self.n;
        self.velocity.clear();
        self.velocity.resize(n, Vector::zeros());
        self.detector_states.clear();
        self.detector_states.resize(n, DetectorState::default());
        self.centres.clear();
        self.centres.resize(n, Vector::zeros());
        self.goal_distance.clear();
        self.goal_distance.resize(n, 0.0);
        self.heading_sin_cos.clear();
        self.heading_sin_cos.resize(n, (0.0, 1.0));
        self.observed_velocity.clear();
        self.observed_velocity.resize(n, Vector::zeros());
        self.hits.clear();
        self.hits.resize(n, 0);
        self.circulation.clear();
        self.circulation.resize(n, (0, 0));
        self.prev.clear();
        self.prev.resize(n, PrevTerms::default());
        self.terms.clear();
        if self.record_terms {
            self.terms.resize(n, ForceTerms::default());
        }
        self.memory.clear();
        self.route.clear();
        self.route_per.clear();
        self.routed_per_robot = false;
        self.route_walls.0 = None;
        self.routes.clear();
        self.point_grid_on = false;
        self.points_rev = None;
        self.witness_rev = None;
        self.cleared = 0;
        self.detections = 0;
        let s = &mut self.scratch;
        for v in [&mut s.pos_x, &mut s.pos_y] {
            v.clear();
            v.reserve(n);
        }
        s.slot_of.clear();
        s.slot_of.resize(n, u32::MAX);
    }

    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        obs.validate(self.n)?;
        check_out(out, self.n)?;
        #[cfg(feature = "parallel")]
        if self.parallel_applies() {
            self.step_parallel(obs, out);
            return Ok(());
        }
        // The passes are all `#[inline(always)]`, so each level compiles them anew.
        let isa = self.isa;
        isa.run(StepJob { c: self, obs, out });
        Ok(())
    }
}
