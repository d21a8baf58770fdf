//! The RVO baseline of the paper: ORCA among the robots only, with no obstacle information
//! (docs/paper-notes.md §3.4).
//!
//! Each robot is an ORCA agent at its effective centre `q` ([`DiffDrive::effective_centre`])
//! with radius `R = r + d` (cap radius plus drive offset) and maximum speed `V_max`. Each
//! control cycle:
//!
//! 1. the agents' positions are set to the measured effective centres, and their velocities to
//!    the effective-centre velocities commanded in the previous cycle (zero at first);
//! 2. each agent's preferred velocity is `V_max · unit(goal − q) · min(1, ‖goal − q‖ /
//!    slow_radius)`;
//! 3. one ORCA velocity computation per agent (RVO2's `computeNeighbors` +
//!    `computeNewVelocity`, see [`crate::orca`]); the simulator does not move the agents;
//! 4. the new velocity is turned into wheel speeds with [`DiffDrive::command`].
//!
//! Robots marked inactive in [`Observation::active`] get a zero command and are not agents
//! at all (no one avoids them).
//!
//! **Coincident robots.** RVO2 returns NaN when two agents are at exactly the same position
//! with the same velocity (it normalises a zero vector). The controller never outputs NaN:
//! when two active agents are closer than [`COINCIDENT_DIST`] (1 µm), every agent of such a
//! pair is displaced by [`COINCIDENT_NUDGE`] (0.1 mm) in the fixed direction `2π i / n` of its
//! robot index `i` and the velocities are computed again, so the pair separates
//! deterministically. Any velocity that is still not finite is replaced by zero, and the
//! rounding excess of ORCA's `|v| ≤ V_max` is clamped away.

use alloc::vec::Vec;

use crate::controller::{Command, Controller, Observation, check_out};
use crate::error::{CoreError, check};
use crate::kinematics::DiffDrive;
use crate::math::{PI, Real, Vector, sin_cos, sqrt};
use crate::orca::{AgentParams, OrcaSimulator};

/// Agents closer than this (m) are treated as coincident and nudged apart (see the module
/// docs).
pub const COINCIDENT_DIST: Real = 1.0e-6;

/// How far a coincident agent is displaced before the velocities are computed again, m.
pub const COINCIDENT_NUDGE: Real = 1.0e-4;

/// Parameters of the RVO baseline. The values are the docs/paper-notes.md §3.3 \[S\] suggestions; the paper
/// gives none.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct RvoParams {
    /// Control period Δt, s; also ORCA's time step (the colliding branch uses `1/period`).
    /// Typical 0.1 (paper \[P\]).
    pub period: Real,
    /// Maximum speed `V_max` of the effective centre, m/s; ORCA's `maxSpeed` and the preferred
    /// speed far from the goal. Typical 0.2 (paper \[P\]).
    pub v_max: Real,
    /// Physical robot radius `r`, m (the 45 mm cap). The ORCA radius is `r + drive.offset`.
    /// Typical 0.0225 (docs/paper-notes.md §1.4).
    pub robot_radius: Real,
    /// ORCA `neighborDist`, m: other robots closer than this are considered. Typical 0.15
    /// (docs/paper-notes.md §3.3 \[S\]).
    pub neighbor_dist: Real,
    /// ORCA `maxNeighbors`: at most this many nearest robots are considered. Typical 7
    /// (docs/paper-notes.md §3.3 \[S\]).
    pub max_neighbors: usize,
    /// ORCA `timeHorizon` for other robots, s. Typical 1.0 (docs/paper-notes.md §3.3 \[S\]).
    pub time_horizon: Real,
    /// ORCA `timeHorizonObst`, s. Unused while the baseline has no obstacles (the paper's RVO
    /// gets none), but it sets RVO2's obstacle query range. Typical 1.0 (docs/orca-notes.md §2, swarm
    /// parameters).
    pub time_horizon_obst: Real,
    /// Distance to the goal below which the preferred speed falls linearly to zero, m.
    /// Typical 0.1 (docs/paper-notes.md §3.3 \[S\]).
    pub slow_radius: Real,
    /// The effective-centre drive model (`d` = offset). Typical [`DiffDrive::TOIO`]
    /// (docs/paper-notes.md §4).
    pub drive: DiffDrive,
}

impl Default for RvoParams {
    fn default() -> Self {
        RvoParams {
            period: 0.1,
            v_max: 0.2,
            robot_radius: crate::kinematics::TOIO_CAP_RADIUS,
            neighbor_dist: 0.15,
            max_neighbors: 7,
            time_horizon: 1.0,
            time_horizon_obst: 1.0,
            slow_radius: 0.1,
            drive: DiffDrive::TOIO,
        }
    }
}

impl RvoParams {
    /// Check every field.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] naming the first non-finite or out-of-range field.
    pub fn validate(&self) -> Result<(), CoreError> {
        check("period", self.period, self.period > 0.0, "> 0 s")?;
        check("v_max", self.v_max, self.v_max > 0.0, "> 0 m/s")?;
        check("robot_radius", self.robot_radius, self.robot_radius >= 0.0, ">= 0 m")?;
        check("neighbor_dist", self.neighbor_dist, self.neighbor_dist >= 0.0, ">= 0 m")?;
        check("time_horizon", self.time_horizon, self.time_horizon > 0.0, "> 0 s")?;
        check("time_horizon_obst", self.time_horizon_obst, self.time_horizon_obst > 0.0, "> 0 s")?;
        check("slow_radius", self.slow_radius, self.slow_radius > 0.0, "> 0 m")?;
        self.drive.validate()
    }

    /// The ORCA agent radius `R = r + d`, m.
    pub fn agent_radius(&self) -> Real {
        self.robot_radius + self.drive.offset
    }

    /// The ORCA parameters of every robot.
    pub fn agent_params(&self) -> AgentParams {
        AgentParams {
            neighbor_dist: self.neighbor_dist,
            max_neighbors: self.max_neighbors,
            time_horizon: self.time_horizon,
            time_horizon_obst: self.time_horizon_obst,
            radius: self.agent_radius(),
            max_speed: self.v_max,
        }
    }

    /// The preferred velocity `V_max · unit(goal − q) · min(1, ‖goal − q‖ / slow_radius)` of
    /// an effective centre at `q`, m/s (zero at the goal).
    pub fn pref_velocity(&self, q: Vector, goal: Vector) -> Vector {
        let e = goal - q;
        let dist = e.norm();
        if dist > 0.0 {
            e * (self.v_max * (dist / self.slow_radius).min(1.0) / dist)
        } else {
            Vector::zeros()
        }
    }
}

/// The RVO (ORCA) baseline controller.
///
/// # Example
/// ```
/// use sph_core::prelude::*;
/// use sph_core::rvo::{RvoController, RvoParams};
///
/// let mut ctrl = RvoController::new(RvoParams::default(), 2).expect("valid parameters");
/// let robots = [
///     RobotObservation::new(Vector::new(0.1, 0.4), 0.0),
///     RobotObservation::new(Vector::new(0.3, 0.4), 3.14),
/// ];
/// let mut out = [Command::default(); 2];
/// ctrl.step(&Observation::new(&robots, Targets::Single(Vector::new(0.75, 0.45))), &mut out)
///     .expect("finite input");
/// assert!(out.iter().all(|c| c.velocity.norm() <= 0.2 + 1e-6));
/// ```
#[derive(Debug, Clone)]
pub struct RvoController {
    params: RvoParams,
    /// The registry name this controller reports.
    name: &'static str,
    n: usize,
    sim: OrcaSimulator,
    /// The effective-centre velocity commanded last cycle, per robot (m/s).
    last_velocity: Vec<Vector>,
    /// Robot index of each ORCA agent.
    agent_robot: Vec<usize>,
    /// Which robots were agents in the last cycle (to know when to rebuild).
    was_active: Vec<bool>,
    /// Scratch: whether each agent is part of a coincident pair.
    coincident: Vec<bool>,
}

impl RvoController {
    /// A controller for `n_robots` robots.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] when `params` is invalid ([`RvoParams::validate`]).
    pub fn new(params: RvoParams, n_robots: usize) -> Result<Self, CoreError> {
        Self::with_name(params, n_robots, "rvo")
    }

    /// A controller for `n_robots` robots reporting `name` (`rvo-assign` for the formation
    /// baseline); otherwise as [`RvoController::new`].
    ///
    /// # Errors
    /// As [`RvoController::new`].
    pub fn with_name(params: RvoParams, n_robots: usize, name: &'static str) -> Result<Self, CoreError> {
        params.validate()?;
        let mut c = RvoController {
            params,
            name,
            n: n_robots,
            sim: OrcaSimulator::new(params.period, params.agent_params()),
            last_velocity: Vec::new(),
            agent_robot: Vec::with_capacity(n_robots),
            was_active: Vec::new(),
            coincident: Vec::with_capacity(n_robots),
        };
        c.reset();
        Ok(c)
    }

    /// The parameters.
    pub fn params(&self) -> &RvoParams {
        &self.params
    }

    /// The ORCA simulator holding the last cycle's agents, neighbours and lines (agent `k` is
    /// robot [`agent_robot`](Self::agent_robot)`(k)`).
    pub fn simulator(&self) -> &OrcaSimulator {
        &self.sim
    }

    /// The robot index of ORCA agent `k` in the last cycle.
    ///
    /// # Panics
    /// If `k` is not an agent of the last cycle.
    pub fn agent_robot(&self, k: usize) -> usize {
        self.agent_robot[k]
    }
}

impl Controller for RvoController {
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

    fn step(&mut self, obs: &Observation<'_>, out: &mut [Command]) -> Result<(), CoreError> {
        obs.validate(self.n)?;
        check_out(out, self.n)?;

        let drive = self.params.drive;

        // (Re)build the agent set when the active robots change; otherwise keep the agents
        // (and so the kd-tree's permutation, as RVO2 would).
        let same_set = (0..self.n).all(|i| obs.is_active(i) == self.was_active[i]);
        if !same_set {
            self.sim.clear_agents();
            self.agent_robot.clear();
            for i in 0..self.n {
                let active = obs.is_active(i);
                self.was_active[i] = active;
                if active {
                    self.agent_robot.push(i);
                    self.sim.add_agent(Vector::zeros());
                } else {
                    // An inactive robot is stopped; it restarts from rest.
                    self.last_velocity[i] = Vector::zeros();
                }
            }
        }

        for (k, &i) in self.agent_robot.iter().enumerate() {
            let r = &obs.robots[i];
            let q = drive.effective_centre(r.position, r.heading);
            self.sim.set_position(k, q);
            self.sim.set_velocity(k, self.last_velocity[i]);
            self.sim.set_pref_velocity(k, self.params.pref_velocity(q, obs.targets.get(i)));
        }

        self.sim.compute_new_velocities();

        // Coincident agents: RVO2 would divide by zero. Nudge and recompute.
        let min_sq = COINCIDENT_DIST * COINCIDENT_DIST;
        let m = self.agent_robot.len();
        self.coincident.clear();
        self.coincident.resize(m, false);
        let mut any = false;
        for k in 0..m {
            for (j, d) in self.sim.agent_neighbors(k) {
                if d < min_sq {
                    self.coincident[k] = true;
                    self.coincident[j] = true;
                    any = true;
                }
            }
        }
        if any {
            for k in 0..m {
                if self.coincident[k] {
                    let i = self.agent_robot[k];
                    // Distinct directions for distinct robots, at least 2π/n apart.
                    let (s, c) = sin_cos(2.0 * PI * i as Real / self.n as Real);
                    let p = self.sim.position(k) + Vector::new(c, s) * COINCIDENT_NUDGE;
                    self.sim.set_position(k, p);
                }
            }
            self.sim.compute_new_velocities();
        }

        for c in out.iter_mut() {
            *c = Command::default();
        }
        for (k, &i) in self.agent_robot.iter().enumerate() {
            let mut v = self.sim.new_velocity(k);
            if !(v.x.is_finite() && v.y.is_finite()) {
                v = Vector::zeros();
            }
            // ORCA keeps |v| <= max_speed up to rounding; clamp that rounding away.
            let n2 = v.norm_squared();
            let vmax = self.params.v_max;
            if n2 > vmax * vmax {
                v *= vmax / sqrt(n2);
            }
            let cmd = drive.command(obs.robots[i].heading, v);
            self.last_velocity[i] = cmd.velocity;
            out[i] = cmd;
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.sim = OrcaSimulator::new(self.params.period, self.params.agent_params());
        self.last_velocity.clear();
        self.last_velocity.resize(self.n, Vector::zeros());
        // Every robot is an agent until an observation marks it inactive.
        self.agent_robot.clear();
        self.agent_robot.extend(0..self.n);
        for _ in 0..self.n {
            self.sim.add_agent(Vector::zeros());
        }
        self.was_active.clear();
        self.was_active.resize(self.n, true);
    }
}
