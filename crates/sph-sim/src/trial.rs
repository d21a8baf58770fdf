//! One trial: random placement, the control loop at the controller's period, physics
//! substeps, the success test and the per-trial metrics.
//!
//! Protocol (paper §V; paper.md §2.1):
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
//!   threshold (the paper's "speed ≤ 0.1 m/s"; paper.md §2.1 reads it as the max over
//!   robots); the trial stops at the first cycle that passes, or at the time limit.
//! - when the profile's latency compensation is active ([`RobotProfile::latency_params`]:
//!   `compensate` and a positive `nominal_latency`, after the scenario's overrides), the
//!   controller — whichever it is — is wrapped in [`sph_core::LatencyCompensated`] for the
//!   trial and sees the poses predicted for the time its command takes effect;
//! - a trial with a non-finite pose, a robot outside the walls (more than one cap radius past
//!   them) or a controller error is *invalid*: reported, never a success.

use serde::{Deserialize, Serialize};
use sph_core::math::{PI, sqrt};
use sph_core::rng::SplitMix64;
use sph_core::{
    Command, Contact, Controller, LatencyCompensated, Observation, Real, RobotObservation, Targets, Vector,
};

use crate::convert::{na_from_array, na_to_array};
use crate::error::SimError;
use crate::profile::RobotProfile;
use crate::robot::Motor;
use crate::scenario::{ROBOT_RADIUS, Scenario};
use crate::world::{ObstacleId, Touch, World};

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

/// Everything measured in one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// The trial seed.
    pub seed: u64,
    /// All robots in the goal disc and slow enough, before the time limit, in a valid trial.
    pub success: bool,
    /// False when a NaN, a robot outside the walls or a controller error ended the trial.
    pub valid: bool,
    /// Why the trial is invalid.
    pub invalid_reason: Option<String>,
    /// Time of the first passing success test, s.
    pub time_to_goal_s: Option<f64>,
    /// Simulated time when the trial ended, s.
    pub sim_time_s: f64,
    /// Path length of each robot's body centre, sampled every control cycle, m.
    pub path_length_m: Vec<f64>,
    /// Mean of `path_length_m`, m.
    pub mean_path_length_m: f64,
    /// Number of collision points the controller inferred (`collision_points().len()`).
    pub collision_points_detected: usize,
    /// The inferred collision points, m.
    pub collision_points: Vec<[Real; 2]>,
    /// Number of contact onsets between a robot and an obstacle or wall (ground truth).
    pub true_contacts: usize,
    /// Of `true_contacts`, those with the boundary walls.
    pub true_wall_contacts: usize,
    /// Smallest centre-to-centre distance between two robots over the trial (every cycle), m.
    pub min_inter_robot_distance_m: f64,
    /// Body centres at the end, m.
    pub final_positions: Vec<[Real; 2]>,
    /// Body centres every control cycle (`[cycle][robot]`), when requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<Vec<Vec<[Real; 2]>>>,
}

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
    let min2 = r.min_spacing * r.min_spacing;
    for _restart in 0..200 {
        let mut pts: Vec<Vector> = Vec::with_capacity(r.count);
        'robot: while pts.len() < r.count {
            for _ in 0..2000 {
                let p = Vector::new(rng.uniform(lo[0] + m, hi[0] - m), rng.uniform(lo[1] + m, hi[1] - m));
                if pts.iter().all(|q| (q - p).norm_squared() >= min2) {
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

/// Standard normal deviate (Box–Muller) from the portable generator.
fn gaussian(rng: &mut SplitMix64) -> Real {
    let u1 = rng.uniform_f64(f64::MIN_POSITIVE, 1.0);
    let u2 = rng.uniform_f64(0.0, 1.0);
    ((-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()) as Real
}

/// Run one trial of `controller` (already built for `scenario.robots.count` robots).
///
/// # Errors
/// Placement failure, or latency-compensation parameters that do not validate; everything that goes wrong during the trial is recorded in the
/// returned [`TrialRecord`] as an invalid trial.
pub fn run_trial(
    scenario: &Scenario,
    controller: &mut dyn Controller,
    opts: &TrialOptions,
) -> Result<TrialRecord, SimError> {
    let n = scenario.robots.count;
    let latency = opts.profile.latency_params(scenario);
    latency
        .validate()
        .map_err(|source| SimError::Controller { controller: controller.name().to_owned(), source })?;
    let mut wrapped;
    let controller: &mut dyn Controller = if latency.is_active() {
        let name = controller.name().to_owned();
        wrapped = LatencyCompensated::new(controller, latency)
            .map_err(|source| SimError::Controller { controller: name, source })?;
        &mut wrapped
    } else {
        controller
    };
    let poses = place_robots(scenario, opts.seed)?;
    let mut world = World::new(scenario, &poses)?;
    let dt_sub = world.dt();
    let period = controller.period();
    let period = if period.is_finite() && period > 0.0 { period } else { 0.1 };
    // Substeps per control cycle: the scenario's substep size, at the controller's period.
    let per_cycle = ((period / dt_sub).round() as u64).max(1);
    let mut motors: Vec<Motor> = (0..n).map(|_| Motor::new(opts.profile, dt_sub)).collect();
    let mut noise_rng = SplitMix64::new(opts.seed ^ 0xA076_1D64_78BD_642F);
    let goal = na_from_array(scenario.goal.point);
    let goal_r2 = scenario.goal.radius * scenario.goal.radius;
    let vmax_goal = scenario.goal.speed_threshold;
    let uses_contacts = controller.uses_contacts();
    let max_cycles = (scenario.time_limit / period).round() as u64;
    // Reported times: cycles × the period read as a decimal (0.1, not 0.100000001490116).
    let period_s = (period as f64 * 1e6).round() / 1e6;

    let mut obs = vec![RobotObservation::default(); n];
    let mut cmds = vec![Command::default(); n];
    let mut contacts: Vec<Option<Contact>> = vec![None; n];
    let mut touching_prev: Vec<Vec<ObstacleId>> = vec![Vec::new(); n];
    let mut touch_buf: Vec<Touch> = Vec::new();
    let mut prev: Vec<Vector> = poses.iter().map(|p| p.0).collect();
    let mut path = vec![0.0f64; n];
    let mut min_dist = f64::INFINITY;
    let mut true_contacts = 0usize;
    let mut wall_contacts = 0usize;
    let mut trajectory = opts.record_trajectory.then(Vec::new);
    let mut invalid: Option<String> = None;
    let mut time_to_goal = None;
    let mut step_index: u64 = 0;
    let mut cycle: u64 = 0;

    loop {
        // Measure: true poses, then the profile's noise and quantisation.
        let mut all_in = true;
        let mut max_speed: Real = 0.0;
        for i in 0..n {
            let (p, h) = world.pose(i);
            if !world.inside_field(i, ROBOT_RADIUS) {
                invalid = Some(format!(
                    "robot {i} at ({}, {}) is {} at t = {:.1} s",
                    p.x,
                    p.y,
                    if p.x.is_finite() && p.y.is_finite() { "outside the walls" } else { "not finite" },
                    cycle as f64 * period_s
                ));
                break;
            }
            if cycle > 0 {
                let d = (p - prev[i]).norm();
                path[i] += d as f64;
                max_speed = max_speed.max(d / period);
            }
            all_in &= (p - goal).norm_squared() <= goal_r2;
            prev[i] = p;
            let mut m = p;
            if opts.profile.position_noise > 0.0 {
                m.x += opts.profile.position_noise * gaussian(&mut noise_rng);
                m.y += opts.profile.position_noise * gaussian(&mut noise_rng);
            }
            obs[i] = RobotObservation::new(
                Vector::new(opts.profile.quantise_position(m.x), opts.profile.quantise_position(m.y)),
                opts.profile.quantise_heading(h),
            );
        }
        if invalid.is_some() {
            break;
        }
        for i in 0..n {
            for j in i + 1..n {
                min_dist = min_dist.min((prev[i] - prev[j]).norm() as f64);
            }
        }
        if let Some(t) = trajectory.as_mut() {
            t.push(prev.iter().map(|p| na_to_array(*p)).collect());
        }
        if cycle > 0 && all_in && max_speed <= vmax_goal {
            time_to_goal = Some(cycle as f64 * period_s);
            break;
        }
        if cycle >= max_cycles {
            break;
        }

        // Control.
        let mut o = Observation::new(&obs, Targets::Single(goal));
        if uses_contacts {
            o = o.with_contacts(&contacts);
        }
        if let Err(e) = controller.step(&o, &mut cmds) {
            invalid = Some(format!("controller error at t = {:.1} s: {e}", cycle as f64 * period_s));
            break;
        }
        for (m, c) in motors.iter_mut().zip(&cmds) {
            m.send(step_index, c.wheels);
        }
        contacts.iter_mut().for_each(|c| *c = None);

        // Physics substeps with the drive model enforced in each.
        for _ in 0..per_cycle {
            for (i, m) in motors.iter_mut().enumerate() {
                let w = m.update(step_index);
                let (v, omega) = m.unicycle(w);
                world.drive(i, v, omega);
            }
            world.step();
            step_index += 1;
            for i in 0..n {
                touch_buf.clear();
                world.touches(i, &mut touch_buf);
                let prev_t = &mut touching_prev[i];
                for t in &touch_buf {
                    if !prev_t.contains(&t.obstacle) {
                        true_contacts += 1;
                        if matches!(t.obstacle, ObstacleId::Wall(_)) {
                            wall_contacts += 1;
                        }
                    }
                }
                prev_t.clear();
                prev_t.extend(touch_buf.iter().map(|t| t.obstacle));
                if let Some(t) = touch_buf.first() {
                    contacts[i] = Some(Contact { point: t.point, normal: t.normal });
                }
            }
        }
        cycle += 1;
    }

    let points: Vec<[Real; 2]> = controller.collision_points().iter().map(|p| na_to_array(*p)).collect();
    let final_positions: Vec<[Real; 2]> = (0..n).map(|i| na_to_array(world.pose(i).0)).collect();
    let valid = invalid.is_none();
    let mean_path = if n > 0 { path.iter().sum::<f64>() / n as f64 } else { 0.0 };
    Ok(TrialRecord {
        seed: opts.seed,
        success: valid && time_to_goal.is_some(),
        valid,
        invalid_reason: invalid,
        time_to_goal_s: if valid { time_to_goal } else { None },
        sim_time_s: cycle as f64 * period_s,
        path_length_m: path,
        mean_path_length_m: mean_path,
        collision_points_detected: points.len(),
        collision_points: points,
        true_contacts,
        true_wall_contacts: wall_contacts,
        min_inter_robot_distance_m: if min_dist.is_finite() { min_dist } else { 0.0 },
        final_positions,
        trajectory,
    })
}

/// Distance helper for tests and metrics: `|a − b|` in m.
pub fn distance(a: [Real; 2], b: [Real; 2]) -> Real {
    sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]))
}
