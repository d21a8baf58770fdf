//! One trial: random placement, the control loop at the controller's period, physics
//! substeps, the success test and the per-trial metrics.
//!
//! Protocol (paper §V; docs/paper-notes.md §2.1):
//! - robots placed uniformly at random in the start rectangle, centres ≥ `min_spacing` apart
//!   and ≥ `edge_margin` from its edges, headings uniform in `[-π, π)`, all drawn from
//!   [`SplitMix64`] seeded with the trial seed (trial index + base seed);
//! - each control cycle the controller sees what a toio reports, every robot's body centre
//!   and heading (with the profile's noise and quantisation), and nothing about obstacles;
//!   only a controller whose `uses_contacts()` is true also gets the contact ground truth of
//!   the cycle (latched: a contact at any substep of the cycle is reported, with the point and
//!   normal of its last substep);
//! - success when every robot's true body centre is within the goal radius and every robot's
//!   true body-centre speed over the last cycle, `|p(t) − p(t − Δt)| / Δt`, is at most the
//!   threshold (the paper's "speed ≤ 0.1 m/s"; docs/paper-notes.md §2.1 reads it as the max over
//!   robots); the trial stops at the first cycle that passes, or at the time limit.
//! - a `[formation]` scenario ([`crate::formation`]) hands the controller one target per robot
//!   (the assignment of its `assignment` key, from the measured poses) and replaces "every
//!   robot in the goal disc" by "at least `success_fraction` of the reachable targets
//!   occupied"; the speed test is the same.
//! - when the profile's latency compensation is active ([`RobotProfile::latency_params`]:
//!   `compensate` and a positive `nominal_latency`, after the scenario's overrides), the
//!   controller — whichever it is — is wrapped in [`sph_core::latency::LatencyCompensated`] for the
//!   trial and sees the poses predicted for the time its command takes effect;
//! - a trial with a non-finite pose, a robot outside the walls (more than one cap radius past
//!   them) or a controller error is *invalid*: reported, never a success.

use sph_core::controller::{Command, Contact, Controller, Observation, RobotObservation, Targets, Workspace};
use sph_core::latency::LatencyCompensated;
use sph_core::math::{PI, sqrt};
use sph_core::math::{Real, Vector};
use sph_core::metrics::{GoalTest, PathMetrics};
use sph_core::rng::SplitMix64;

use crate::convert::{na_from_array, na_to_array};
use crate::error::SimError;
use crate::formation::FormationRun;
use crate::profile::RobotProfile;
use crate::robot::Motor;
use crate::scenario::{ROBOT_RADIUS, Scenario};
use crate::world::{ObstacleId, Touch, World};

mod occupancy;
mod record;
pub use record::{EndState, TrialMeasurements, TrialRecord};

/// Options of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialOptions {
    /// The robot model.
    pub profile: RobotProfile,
    /// The trial seed (placement, headings, noise).
    pub seed: u64,
    /// Record every robot's body centre every control cycle.
    pub record_trajectory: bool,
}

/// Fewest robots for which a trial records [`TrialRecord::goal_fraction`] and
/// [`TrialRecord::time_to_95_percent_in_goal_s`]: the large-swarm success measures, left out
/// of the paper-sized fields (≤ 30 robots) so that their records stay as they were.
pub const GOAL_FRACTION_MIN_ROBOTS: usize = 100;

/// Control cycles between two entries of [`TrialRecord::goal_fraction`]: 10 (1 s at the
/// 0.1 s period), fine enough for a fraction-against-time plot of a 100 s trial.
pub const GOAL_FRACTION_EVERY: u64 = 10;

/// The window of [`TrialRecord::centroid_drift_final_m`], s: 10 s, a tenth of the paper's
/// time limit, long enough that a swarm which is only slow (0.005 m/s) still moves 5 cm.
pub const DRIFT_WINDOW_S: f64 = 10.0;

/// Draw the start poses (body centre, heading) of a trial.
///
/// # Errors
/// [`SimError::Placement`] when the robots do not fit (after 200 restarts of 2,000 attempts
/// per robot); [`Scenario::validate`] rules out areas that are clearly too small.
pub fn place_robots(scenario: &Scenario, seed: u64) -> Result<Vec<(Vector, Real)>, SimError> {
    let r = &scenario.robots;
    let mut rng = SplitMix64::new(seed);
    let (lo, hi) = (scenario.start.min, scenario.start.max);
    let m = r.edge_margin;
    for _restart in 0..200 {
        let mut pts: Vec<Vector> = Vec::with_capacity(r.count);
        let mut free = occupancy::Occupancy::new(lo, hi, r.min_spacing);
        'robot: while pts.len() < r.count {
            for _ in 0..2000 {
                let p = Vector::new(rng.uniform(lo[0] + m, hi[0] - m), rng.uniform(lo[1] + m, hi[1] - m));
                if free.is_free(p) {
                    free.add(p);
                    pts.push(p);
                    continue 'robot;
                }
            }
            break;
        }
        if pts.len() == r.count {
            return Ok(pts.into_iter().map(|p| (p, rng.uniform(-PI, PI))).collect());
        }
    }
    Err(SimError::Placement { count: r.count, seed })
}

/// How a trial stands after a control cycle ([`Trial::step`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StepOutcome {
    /// The trial goes on: the next [`Trial::step`] runs another control cycle.
    Running,
    /// The success test passed (every robot in the goal disc and slow enough).
    Success,
    /// The time limit was reached without success.
    TimeLimit,
    /// A non-finite pose, a robot outside the walls or a controller error ended the trial
    /// ([`Trial::invalid_reason`] says which).
    Invalid,
}

impl StepOutcome {
    /// Whether the trial has ended (anything but [`StepOutcome::Running`]).
    pub fn is_finished(self) -> bool {
        self != StepOutcome::Running
    }
}

/// The controller a trial drives: as given, or wrapped for latency compensation.
enum MaybeCompensated<C: Controller> {
    Plain(C),
    Compensated(LatencyCompensated<C>),
}

impl<C: Controller> MaybeCompensated<C> {
    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), sph_core::error::CoreError> {
        match self {
            MaybeCompensated::Plain(c) => c.step(obs, out),
            MaybeCompensated::Compensated(c) => c.step(obs, out),
        }
    }

    fn inner(&self) -> &C {
        match self {
            MaybeCompensated::Plain(c) => c,
            MaybeCompensated::Compensated(c) => c.inner(),
        }
    }

    fn inner_mut(&mut self) -> &mut C {
        match self {
            MaybeCompensated::Plain(c) => c,
            MaybeCompensated::Compensated(c) => c.inner_mut(),
        }
    }

    fn collision_points(&self) -> &[Vector] {
        self.inner().collision_points()
    }
}

/// One trial, a control cycle at a time: the only trial loop ([`run_trial`] and the Python
/// `Simulation` are built on it).
///
/// [`Trial::new`] places the robots, builds the world and takes the first measurement (cycle
/// 0, time 0); each [`Trial::step`] runs one control cycle — the controller on the measured
/// poses, the commands into the motor model, the physics substeps with contact bookkeeping —
/// then measures again and applies the success test and the time limit (the protocol of the
/// [module docs](self)). Once finished, `step` does nothing. [`Trial::record`] is the record
/// so far; [`Trial::finish`] the final one, equal to what [`run_trial`] returns for the same
/// controller and options.
///
/// `C` is any controller, owned (`Box<dyn Controller>`, a concrete type) or borrowed
/// (`&mut dyn Controller`); when the profile's latency compensation is active it is wrapped in
/// [`LatencyCompensated`] for the trial.
///
/// ```
/// use sph_core::registry::ControllerKind;
/// use sph_sim::{ControllerFactory, ControllerSpec, RobotProfile, Scenario, StepOutcome, Trial, TrialOptions};
///
/// let mut field = Scenario::builtin("barricade")?;
/// field.time_limit = 1.0;
/// let spec = ControllerSpec::for_scenario(ControllerKind::Bound, &field, "barricade")?;
/// let opts = TrialOptions { profile: RobotProfile::IDEAL, seed: 7, record_trajectory: false };
/// let mut trial = Trial::new(&field, spec.build(field.robots.count, 7)?, &opts)?;
/// assert_eq!((trial.cycle(), trial.time()), (0, 0.0));
/// let start = trial.positions().to_vec();
/// assert_eq!(trial.step(), StepOutcome::Running);
/// assert_eq!(trial.time(), 0.1);
/// assert!(trial.positions().iter().zip(&start).all(|(p, q)| p != q)); // everyone drove
/// assert_eq!(trial.commands().len(), field.robots.count);
/// while !trial.step().is_finished() {}
/// assert_eq!(trial.outcome(), StepOutcome::TimeLimit); // the wall is in the way
/// let record = trial.finish();
/// assert!(record.valid && !record.success && record.sim_time_s == 1.0);
/// # Ok::<(), sph_sim::SimError>(())
/// ```
pub struct Trial<C: Controller> {
    controller: MaybeCompensated<C>,
    world: World,
    motors: Vec<Motor>,
    noise_rng: SplitMix64,
    profile: RobotProfile,
    seed: u64,
    goal: GoalTest,
    /// The field's extent, handed to the controller as the area the robots are localised in
    /// (the mat), m.
    workspace: Workspace,
    uses_contacts: bool,
    max_cycles: u64,
    period: Real,
    /// The period read as a decimal (0.1, not 0.100000001490116): reported times are
    /// cycles × this.
    period_s: f64,
    /// Substeps per control cycle.
    per_cycle: u64,
    obs: Vec<RobotObservation>,
    cmds: Vec<Command>,
    contacts: Vec<Option<Contact>>,
    touching_prev: Vec<Vec<ObstacleId>>,
    touch_buf: Vec<Touch>,
    /// True body centres and headings at the last measurement.
    prev: Vec<Vector>,
    headings: Vec<Real>,
    /// Path lengths and the smallest distance, on the true body centres.
    metrics: PathMetrics,
    true_contacts: usize,
    wall_contacts: usize,
    trajectory: Option<Vec<Vec<[Real; 2]>>>,
    /// The start rectangle, for the centroid's departure.
    start: ([Real; 2], [Real; 2]),
    max_departure: f64,
    first_all_in: Option<f64>,
    /// [`TrialRecord::goal_fraction`] so far.
    goal_fraction: Vec<f32>,
    /// [`TrialRecord::time_to_95_percent_in_goal_s`].
    first_95_in: Option<f64>,
    last_max_speed: Real,
    /// The centroid at the last measurements, at most `drift_cycles + 1` of them.
    centroids: std::collections::VecDeque<Vector>,
    drift_cycles: usize,
    invalid: Option<String>,
    time_to_goal: Option<f64>,
    step_index: u64,
    cycle: u64,
    outcome: StepOutcome,
    /// The formation of a `[formation]` scenario: per-robot targets and its success test.
    formation: Option<FormationRun>,
}

impl<C: Controller> Trial<C> {
    /// Start a trial of `controller` (already built for `scenario.robots.count` robots): place
    /// the robots from `opts.seed`, build the world and measure the start poses.
    ///
    /// # Errors
    /// Latency-compensation parameters that do not validate ([`SimError::Controller`]), a
    /// placement failure ([`SimError::Placement`]) or a world that cannot be built; everything
    /// that goes wrong later is recorded as an invalid trial.
    pub fn new(scenario: &Scenario, controller: C, opts: &TrialOptions) -> Result<Trial<C>, SimError> {
        let n = scenario.robots.count;
        let latency = opts.profile.latency_params(scenario);
        latency
            .validate()
            .map_err(|source| SimError::Controller { controller: controller.name().to_owned(), source })?;
        let controller = if latency.is_active() {
            let name = controller.name().to_owned();
            MaybeCompensated::Compensated(
                LatencyCompensated::new(controller, latency)
                    .map_err(|source| SimError::Controller { controller: name, source })?,
            )
        } else {
            MaybeCompensated::Plain(controller)
        };
        let poses = place_robots(scenario, opts.seed)?;
        let world = World::new(scenario, &poses)?;
        let dt_sub = world.dt();
        let period = controller.inner().period();
        let period = if period.is_finite() && period > 0.0 { period } else { 0.1 };
        let mut trial = Trial {
            uses_contacts: controller.inner().uses_contacts(),
            controller,
            world,
            // Substeps per control cycle: the scenario's substep size, at the controller's period.
            per_cycle: ((period / dt_sub).round() as u64).max(1),
            motors: (0..n)
                .map(|i| Motor::with_link_seed(opts.profile, dt_sub, link_seed(opts.seed, i)))
                .collect(),
            noise_rng: SplitMix64::new(opts.seed ^ 0xA076_1D64_78BD_642F),
            profile: opts.profile,
            seed: opts.seed,
            goal: GoalTest {
                goal: na_from_array(scenario.goal.point),
                radius: scenario.goal.radius,
                speed_threshold: scenario.goal.speed_threshold,
            },
            max_cycles: (scenario.time_limit / period).round() as u64,
            period,
            period_s: (period as f64 * 1e6).round() / 1e6,
            obs: vec![RobotObservation::default(); n],
            workspace: Workspace::new(
                Vector::zeros(),
                Vector::new(scenario.field.width as Real, scenario.field.height as Real),
            ),
            cmds: vec![Command::default(); n],
            contacts: vec![None; n],
            touching_prev: vec![Vec::new(); n],
            touch_buf: Vec::new(),
            prev: poses.iter().map(|p| p.0).collect(),
            headings: poses.iter().map(|p| p.1).collect(),
            metrics: PathMetrics::new(n),
            true_contacts: 0,
            wall_contacts: 0,
            trajectory: opts.record_trajectory.then(Vec::new),
            start: (scenario.start.min, scenario.start.max),
            max_departure: 0.0,
            first_all_in: None,
            goal_fraction: Vec::new(),
            first_95_in: None,
            last_max_speed: 0.0,
            centroids: std::collections::VecDeque::new(),
            drift_cycles: (DRIFT_WINDOW_S / period as f64).round().max(1.0) as usize,
            invalid: None,
            time_to_goal: None,
            step_index: 0,
            cycle: 0,
            outcome: StepOutcome::Running,
            formation: scenario.formation.is_some().then(|| FormationRun::new(scenario)).transpose()?,
        };
        trial.measure();
        if let Some(f) = trial.formation.as_mut() {
            f.update_assignment(0, &trial.obs, &[]).map_err(|e| {
                SimError::scenario(&scenario.name, "formation", format!("the first assignment failed: {e}"))
            })?;
        }
        Ok(trial)
    }

    /// Measure: true poses, then the profile's noise and quantisation into the observations;
    /// the path, distance and trajectory bookkeeping; the validity and success tests and the
    /// time limit.
    fn measure(&mut self) {
        let n = self.obs.len();
        let mut all_in = true;
        let mut in_goal = 0usize;
        let mut max_speed: Real = 0.0;
        for i in 0..n {
            let (p, h) = self.world.pose(i);
            if !self.world.inside_field(i, ROBOT_RADIUS) {
                self.invalid = Some(format!(
                    "robot {i} at ({}, {}) is {} at t = {:.1} s",
                    p.x,
                    p.y,
                    if p.x.is_finite() && p.y.is_finite() { "outside the walls" } else { "not finite" },
                    self.time()
                ));
                self.outcome = StepOutcome::Invalid;
                return;
            }
            if self.cycle > 0 {
                max_speed = max_speed.max(self.metrics.step(i, self.prev[i], p, self.period));
            }
            let inside = self.goal.contains(p);
            all_in &= inside;
            in_goal += inside as usize;
            self.prev[i] = p;
            self.headings[i] = h;
            let mut m = p;
            if self.profile.position_noise > 0.0 {
                m.x += self.profile.position_noise * self.noise_rng.gaussian();
                m.y += self.profile.position_noise * self.noise_rng.gaussian();
            }
            self.obs[i] = RobotObservation::new(
                Vector::new(self.profile.quantise_position(m.x), self.profile.quantise_position(m.y)),
                self.profile.quantise_heading(h),
            );
        }
        self.metrics.spacing(&self.prev);
        if let Some(t) = self.trajectory.as_mut() {
            t.push(self.prev.iter().map(|p| na_to_array(*p)).collect());
        }
        // End-state bookkeeping for the failure classification (observes only: no number of
        // the trial depends on it).
        if n > 0 {
            let c = self.prev.iter().fold(Vector::zeros(), |a, p| a + p) / n as Real;
            let (lo, hi) = self.start;
            let dx = (lo[0] - c.x).max(c.x - hi[0]).max(0.0);
            let dy = (lo[1] - c.y).max(c.y - hi[1]).max(0.0);
            self.max_departure = self.max_departure.max((dx as f64).hypot(dy as f64));
            if self.centroids.len() > self.drift_cycles {
                self.centroids.pop_front();
            }
            self.centroids.push_back(c);
        }
        self.last_max_speed = max_speed;
        if all_in && self.first_all_in.is_none() {
            self.first_all_in = Some(self.time());
        }
        if n >= GOAL_FRACTION_MIN_ROBOTS {
            let fraction = in_goal as f64 / n as f64;
            if self.cycle.is_multiple_of(GOAL_FRACTION_EVERY) {
                self.goal_fraction.push(fraction as f32);
            }
            if fraction >= 0.95 && self.first_95_in.is_none() {
                self.first_95_in = Some(self.time());
            }
        }
        // A formation replaces "every robot in the goal disc" by its occupancy.
        let (cycle, time, period_s) = (self.cycle, self.time(), self.period_s);
        let formed = self.formation.as_mut().map(|f| f.measure(cycle, time, period_s, &self.prev));
        if self.goal.passes(self.cycle, formed.unwrap_or(all_in), max_speed) {
            self.time_to_goal = Some(self.time());
            self.outcome = StepOutcome::Success;
        } else if self.cycle >= self.max_cycles {
            self.outcome = StepOutcome::TimeLimit;
        }
    }

    /// Run one control cycle — the controller on the current observations (and, for a
    /// contact-aware controller, the contacts latched over the last cycle), the commands into
    /// the motor model, the physics substeps with the drive enforced in each — then measure and
    /// test for the end. Returns the outcome; on a finished trial does nothing and returns it
    /// again.
    ///
    /// Nothing here fails: a controller error or a robot that leaves the field makes the trial
    /// invalid ([`StepOutcome::Invalid`], [`Trial::invalid_reason`]).
    pub fn step(&mut self) -> StepOutcome {
        if self.outcome.is_finished() {
            return self.outcome;
        }
        // Control.
        if let Some(f) = self.formation.as_mut()
            && let Err(e) = f.update_assignment(self.cycle, &self.obs, self.controller.collision_points())
        {
            self.invalid = Some(format!("formation assignment at t = {:.1} s: {e}", self.time()));
            self.outcome = StepOutcome::Invalid;
            return self.outcome;
        }
        let targets = match &self.formation {
            Some(f) => Targets::PerRobot(f.assigned()),
            None => Targets::Single(self.goal.goal),
        };
        let mut o = Observation::new(&self.obs, targets).with_workspace(self.workspace);
        if self.uses_contacts {
            o = o.with_contacts(&self.contacts);
        }
        if let Err(e) = self.controller.step(&o, &mut self.cmds) {
            self.invalid = Some(format!("controller error at t = {:.1} s: {e}", self.time()));
            self.outcome = StepOutcome::Invalid;
            return self.outcome;
        }
        for (m, c) in self.motors.iter_mut().zip(&self.cmds) {
            m.send(self.step_index, c.wheels);
        }
        self.contacts.iter_mut().for_each(|c| *c = None);

        // Physics substeps with the drive model enforced in each.
        let n = self.obs.len();
        for _ in 0..self.per_cycle {
            for (i, m) in self.motors.iter_mut().enumerate() {
                let w = m.update(self.step_index);
                let (v, omega) = m.unicycle(w);
                self.world.drive(i, v, omega);
            }
            self.world.step();
            self.step_index += 1;
            for i in 0..n {
                self.touch_buf.clear();
                self.world.touches(i, &mut self.touch_buf);
                let prev_t = &mut self.touching_prev[i];
                for t in &self.touch_buf {
                    if !prev_t.contains(&t.obstacle) {
                        self.true_contacts += 1;
                        if matches!(t.obstacle, ObstacleId::Wall(_)) {
                            self.wall_contacts += 1;
                        }
                    }
                }
                prev_t.clear();
                prev_t.extend(self.touch_buf.iter().map(|t| t.obstacle));
                if let Some(t) = self.touch_buf.first() {
                    self.contacts[i] = Some(Contact { point: t.point, normal: t.normal });
                }
            }
        }
        self.cycle += 1;
        self.measure();
        self.outcome
    }

    /// Step until the trial ends; returns how it ended.
    pub fn run_to_end(&mut self) -> StepOutcome {
        while !self.step().is_finished() {}
        self.outcome
    }

    /// How the trial stands: [`StepOutcome::Running`] until it ends.
    pub fn outcome(&self) -> StepOutcome {
        self.outcome
    }

    /// Whether the trial has ended (success, time limit or invalid).
    pub fn is_finished(&self) -> bool {
        self.outcome.is_finished()
    }

    /// Whether the success test has passed (in a valid trial).
    pub fn is_success(&self) -> bool {
        self.invalid.is_none() && self.time_to_goal.is_some()
    }

    /// False once a non-finite pose, a robot outside the walls or a controller error ended
    /// the trial.
    pub fn is_valid(&self) -> bool {
        self.invalid.is_none()
    }

    /// Why the trial is invalid.
    pub fn invalid_reason(&self) -> Option<&str> {
        self.invalid.as_deref()
    }

    /// Time of the passing success test, s.
    pub fn time_to_goal(&self) -> Option<f64> {
        self.time_to_goal
    }

    /// Control cycles run so far.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// Simulated time, s: cycles × the control period (read as a decimal, so 0.1 s cycles give
    /// 0.1, 0.2, …, as in the records).
    pub fn time(&self) -> f64 {
        self.cycle as f64 * self.period_s
    }

    /// The control period, s (the controller's, or 0.1 s when it reports no usable one).
    pub fn period(&self) -> Real {
        self.period
    }

    /// The trial seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.obs.len()
    }

    /// True body centres at the last measurement (the end of the last cycle), m. After an
    /// invalid measurement, robots from the offending one on keep their previous position.
    pub fn positions(&self) -> &[Vector] {
        &self.prev
    }

    /// True headings at the last measurement, rad.
    pub fn headings(&self) -> &[Real] {
        &self.headings
    }

    /// What the controller sees next cycle: the measured poses with the profile's noise and
    /// quantisation.
    pub fn observations(&self) -> &[RobotObservation] {
        &self.obs
    }

    /// The commands of the last control cycle (all zero before the first).
    pub fn commands(&self) -> &[Command] {
        &self.cmds
    }

    /// The contacts latched over the last cycle (ground truth: the point and normal of the
    /// last substep with a contact), per robot; handed to the controller only when it
    /// [uses contacts](Controller::uses_contacts).
    pub fn contacts(&self) -> &[Option<Contact>] {
        &self.contacts
    }

    /// The collision points the controller has inferred so far, m.
    pub fn collision_points(&self) -> &[Vector] {
        self.controller.collision_points()
    }

    /// Body centres at every measurement so far (`[cycle][robot]`, `cycle() + 1` rows), when
    /// [`TrialOptions::record_trajectory`] asked for them.
    pub fn trajectory(&self) -> Option<&[Vec<[Real; 2]>]> {
        self.trajectory.as_deref()
    }

    /// The formation (targets, assignment, evaluator) of a `[formation]` scenario.
    pub fn formation(&self) -> Option<&FormationRun> {
        self.formation.as_ref()
    }

    /// The physics world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The controller as given to [`Trial::new`] (without the latency compensator).
    pub fn controller(&self) -> &C {
        self.controller.inner()
    }

    /// The controller, mutable: for a controller driven from outside the trial (its next
    /// commands set between steps). Resetting or rebuilding it mid-trial is the caller's
    /// business.
    pub fn controller_mut(&mut self) -> &mut C {
        self.controller.inner_mut()
    }

    /// The record so far (the final one once finished).
    pub fn record(&self) -> TrialRecord {
        self.record_with(self.metrics.path_lengths().to_vec(), self.trajectory.clone())
    }

    /// End the trial where it stands and return its record (call it once
    /// [`Trial::is_finished`], or after [`Trial::run_to_end`], for the protocol's record).
    pub fn finish(mut self) -> TrialRecord {
        let path = self.metrics.take_path_lengths();
        let trajectory = self.trajectory.take();
        self.record_with(path, trajectory)
    }

    fn record_with(&self, path: Vec<f64>, trajectory: Option<Vec<Vec<[Real; 2]>>>) -> TrialRecord {
        let n = self.robot_count();
        let final_positions: Vec<[Real; 2]> = (0..n).map(|i| na_to_array(self.world.pose(i).0)).collect();
        let end_state = EndState {
            max_centroid_departure_m: self.max_departure,
            robots_in_goal_final: final_positions
                .iter()
                .filter(|p| self.goal.contains(na_from_array(**p)))
                .count(),
            max_goal_excess_final_m: final_positions
                .iter()
                .map(|p| ((na_from_array(*p) - self.goal.goal).norm() - self.goal.radius) as f64)
                .reduce(f64::max)
                .unwrap_or(0.0),
            first_all_in_goal_s: self.first_all_in,
            goal_fraction: self.goal_fraction.clone(),
            time_to_95_percent_in_goal_s: self.first_95_in,
            final_max_speed_mps: self.last_max_speed as f64,
            centroid_drift_final_m: match (self.centroids.front(), self.centroids.back()) {
                (Some(a), Some(b)) => (b - a).norm() as f64,
                _ => 0.0,
            },
        };
        let formation = self
            .formation
            .as_ref()
            .map(|f| f.record(&final_positions.iter().map(|p| na_from_array(*p)).collect::<Vec<_>>()));
        TrialRecord::from_measurements(TrialMeasurements {
            seed: self.seed,
            invalid_reason: self.invalid.clone(),
            time_to_goal_s: self.time_to_goal,
            sim_time_s: self.time(),
            path_length_m: path,
            collision_points: self.collision_points().iter().map(|p| na_to_array(*p)).collect(),
            true_contacts: self.true_contacts,
            true_wall_contacts: self.wall_contacts,
            min_distance_m: self.metrics.min_distance(),
            final_positions,
            end_state: Some(end_state),
            trajectory,
            formation,
        })
    }
}

/// Run one trial of `controller` (already built for `scenario.robots.count` robots) to the
/// end: [`Trial::new`], [`Trial::run_to_end`], [`Trial::finish`].
///
/// # Errors
/// As [`Trial::new`]: placement failure, or latency-compensation parameters that do not
/// validate; everything that goes wrong during the trial is recorded in the returned
/// [`TrialRecord`] as an invalid trial.
pub fn run_trial(
    scenario: &Scenario,
    controller: &mut dyn Controller,
    opts: &TrialOptions,
) -> Result<TrialRecord, SimError> {
    let mut trial = Trial::new(scenario, controller, opts)?;
    trial.run_to_end();
    Ok(trial.finish())
}

/// Distance helper for tests and metrics: `|a − b|` in m.
pub fn distance(a: [Real; 2], b: [Real; 2]) -> Real {
    sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]))
}

/// The seed of robot `i`'s link draws (jitter, loss) in a trial of seed `seed`: distinct per
/// robot and from the trial's other streams.
fn link_seed(seed: u64, i: usize) -> u64 {
    (seed ^ 0x5851_F42D_4C95_7F2D).wrapping_add((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}
