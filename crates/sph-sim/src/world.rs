//! The Rapier2d world of one trial: the field's walls and obstacles as fixed colliders, each
//! robot a dynamic disc, zero gravity (top-down).
//!
//! ## Drive model (enforced every physics substep)
//! Before every substep each robot's motion is *set* from its motor state: the heading
//! advances by `ω·dt` and the linear velocity is `v · (cos θ, sin θ)` at the mid-substep
//! heading (forward only: the lateral component is removed). Rotation is locked in the
//! physics: the wheels' grip on the mat is taken to resist the yaw torque of contact
//! friction, so contacts move a robot but never turn it (a modelling choice \[S\]; the
//! controller turns it). The solver then resolves contacts within the substep: the normal
//! component into an obstacle is removed, and Coulomb friction (coefficient μ) removes up to
//! μ times the normal velocity change from the sliding component. So a robot driven into a
//! wall within `atan μ` of head-on stalls, a more oblique one slides along it, and robots
//! push each other. Any sideways motion therefore comes from contacts only; it is discarded
//! at the next substep, as wheels that do not slip would. This is the toio SDK for Unity's
//! approach (it sets the velocity change through `Rigidbody.AddForce(…, VelocityChange)`
//! each physics step; docs/paper-notes.md §5.1) with Rapier's contact solver.
//!
//! ## Integration parameters
//! `length_unit = 0.1` (Rapier is tuned for metre-sized bodies; our caps are 22.5 mm), which
//! scales Rapier's slop to 0.5 mm and its maximum corrective velocity to 0.3 m/s. The
//! prediction distance is set to 8 mm, more than a robot's largest travel in one 16.7 ms
//! substep (5.4 mm), so contacts are found before penetration. Contact recycling is off (contact
//! points are recomputed every substep). Sleeping is off for robots.
//!
//! ## Large swarms
//! From [`LARGE_WORLD_MIN_ROBOTS`] robots the world keeps each robot's heading in an array of
//! its own instead of in the Rapier body's rotation (rotation is locked, and a disc's
//! contacts do not depend on it), so that driving a robot only sets its velocity and Rapier
//! no longer re-registers every body as moved by hand each substep; and it finds the robots
//! touching a fixed collider once per substep from the fixed colliders' side (a few hundred)
//! instead of walking every robot's contact pairs. Same model, not the same bits: contacts
//! are computed in each body's frame, so a body frame that stays put rounds differently.
//! Smaller worlds (every paper-sized field) run exactly as before (docs/scale.md §5).

use rapier2d::prelude::*;
use sph_core::math::{Real, Vector};

use crate::convert::{heading_of, vec_from_na, vec_to_na};
use crate::error::SimError;
use crate::scenario::{ROBOT_RADIUS, Scenario};

/// What a fixed collider is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ObstacleId {
    /// One of the four boundary walls (0 left, 1 right, 2 bottom, 3 top).
    Wall(u8),
    /// `scenario.obstacles[k]`.
    Obstacle(usize),
}

const TAG_ROBOT: u128 = 1 << 64;
const TAG_WALL: u128 = 2 << 64;
const TAG_OBSTACLE: u128 = 3 << 64;
const TAG_MASK: u128 = !((1u128 << 64) - 1);

fn decode(user_data: u128) -> Option<ObstacleId> {
    let idx = (user_data & ((1u128 << 64) - 1)) as usize;
    match user_data & TAG_MASK {
        TAG_WALL => Some(ObstacleId::Wall(idx as u8)),
        TAG_OBSTACLE => Some(ObstacleId::Obstacle(idx)),
        _ => None,
    }
}

/// A robot touching a fixed collider.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// What it touches.
    pub obstacle: ObstacleId,
    /// The closest point of the obstacle to the robot's centre, m.
    pub point: Vector,
    /// Unit normal from the obstacle towards the robot.
    pub normal: Vector,
    /// Gap between cap and obstacle, m (negative when penetrating).
    pub gap: Real,
}

/// Fewest robots for which a [`World`] runs in its large-swarm form (module docs): 1,000,
/// the smallest large field (scenarios/large/); every paper-sized field has at most 30.
pub const LARGE_WORLD_MIN_ROBOTS: usize = 1000;

/// The large-swarm form's state: the headings and the touch table of the last substep.
struct Large {
    /// Each robot's heading, as Rapier's rotation type (the same arithmetic as the body's).
    headings: Vec<Rotation>,
    /// The walls and obstacles.
    fixed: Vec<ColliderHandle>,
    /// Robot `i`'s touches are `touches[start[i]..start[i + 1]]`, nearest first.
    start: Vec<usize>,
    touches: Vec<Touch>,
    scratch: Vec<(usize, Touch)>,
}

/// The physics world of one trial.
pub struct World {
    pw: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    colliders: Vec<ColliderHandle>,
    radius: Real,
    width: Real,
    height: Real,
    tolerance: Real,
    large: Option<Large>,
}

impl World {
    /// Build the walls and obstacles of `scenario`, with robots at body centres `poses`
    /// (position, heading).
    ///
    /// # Errors
    /// Only for an unvalidated scenario whose obstacles cannot be built.
    pub fn new(scenario: &Scenario, poses: &[(Vector, Real)]) -> Result<World, SimError> {
        let p = &scenario.physics;
        let mut pw = PhysicsWorld::new();
        pw.gravity = rapier2d::math::Vector::ZERO;
        let ip = &mut pw.integration_parameters;
        ip.dt = 0.1 / p.substeps as Real;
        ip.length_unit = 0.1;
        ip.normalized_prediction_distance = 0.008 / ip.length_unit;
        ip.num_solver_iterations = p.solver_iterations as usize;
        // Contact recycling would keep a pair's points while it drifts less than 5 mm at this
        // length unit, a fifth of a pillar's radius: recompute every substep instead.
        ip.contact_recycling = false;

        // Friction: Rapier combines the two colliders' coefficients; with the `Multiply` rule
        // on every collider, robots get √μ_rr (so robot–robot pairs give μ_rr) and fixed
        // colliders μ_ro/√μ_rr (so robot–obstacle pairs give μ_ro exactly).
        let rr = p.robot_friction.max(1e-6).sqrt();
        let obstacle_friction = p.friction / rr;
        let fixed = |shape: SharedShape, pose: Pose, tag: u128| {
            ColliderBuilder::new(shape)
                .position(pose)
                .friction(obstacle_friction)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(p.restitution)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .user_data(tag)
        };
        let (w, h, t) = (scenario.field.width, scenario.field.height, scenario.field.wall_thickness);
        let walls = [
            ((-0.5 * t, 0.5 * h), (0.5 * t, 0.5 * h + t)),
            ((w + 0.5 * t, 0.5 * h), (0.5 * t, 0.5 * h + t)),
            ((0.5 * w, -0.5 * t), (0.5 * w + t, 0.5 * t)),
            ((0.5 * w, h + 0.5 * t), (0.5 * w + t, 0.5 * t)),
        ];
        let mut fixed_handles = Vec::new();
        for (k, ((cx, cy), (hx, hy))) in walls.into_iter().enumerate() {
            let pose = Pose::from_translation(rapier2d::math::Vector::new(cx, cy));
            fixed_handles.push(
                pw.insert_collider(fixed(SharedShape::cuboid(hx, hy), pose, TAG_WALL | k as u128), None),
            );
        }
        for (k, pose, shape) in scenario.obstacle_shapes()? {
            fixed_handles.push(pw.insert_collider(fixed(shape, pose, TAG_OBSTACLE | k as u128), None));
        }
        let mut bodies = Vec::with_capacity(poses.len());
        let mut colliders = Vec::with_capacity(poses.len());
        for (i, &(pos, heading)) in poses.iter().enumerate() {
            let body = RigidBodyBuilder::dynamic()
                .translation(vec_from_na(pos))
                .rotation(heading)
                .lock_rotations()
                .can_sleep(false)
                .user_data(TAG_ROBOT | i as u128);
            let coll = ColliderBuilder::ball(ROBOT_RADIUS)
                .mass(p.robot_mass)
                .friction(rr)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .restitution(p.restitution)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .user_data(TAG_ROBOT | i as u128);
            let (b, c) = pw.insert(body, coll);
            bodies.push(b);
            colliders.push(c);
        }
        let large = (poses.len() >= LARGE_WORLD_MIN_ROBOTS).then(|| Large {
            headings: poses.iter().map(|&(_, heading)| Rotation::new(heading)).collect(),
            fixed: fixed_handles,
            start: vec![0; poses.len() + 1],
            touches: Vec::new(),
            scratch: Vec::new(),
        });
        Ok(World {
            pw,
            bodies,
            colliders,
            radius: ROBOT_RADIUS,
            width: w,
            height: h,
            tolerance: p.contact_tolerance,
            large,
        })
    }

    /// Whether this world runs in the large-swarm form (at least [`LARGE_WORLD_MIN_ROBOTS`]
    /// robots; module docs).
    pub fn is_large(&self) -> bool {
        self.large.is_some()
    }

    /// Number of robots.
    pub fn robot_count(&self) -> usize {
        self.bodies.len()
    }

    /// The physics substep, s.
    pub fn dt(&self) -> Real {
        self.pw.integration_parameters.dt
    }

    /// Body centre (m) and heading (rad, `[-π, π)`) of robot `i`.
    pub fn pose(&self, i: usize) -> (Vector, Real) {
        match (self.pw.bodies.get(self.bodies[i]), &self.large) {
            (Some(b), Some(l)) => (vec_to_na(b.translation()), heading_of(&l.headings[i])),
            (Some(b), None) => (vec_to_na(b.translation()), heading_of(b.rotation())),
            (None, _) => (Vector::new(Real::NAN, Real::NAN), Real::NAN),
        }
    }

    /// Set robot `i`'s motion for the next substep from its forward speed `v` (m/s) and turn
    /// rate `omega` (rad/s): the heading advances by `ω·dt` and the linear velocity is
    /// `v` along the mid-substep heading (exact to second order on an arc), with no lateral
    /// component. Contacts then act on the translation only.
    pub fn drive(&mut self, i: usize, v: Real, omega: Real) {
        let dt = self.pw.integration_parameters.dt;
        if let Some(l) = &mut self.large {
            // The same arithmetic on the heading kept here; the body only gets its velocity
            // (it never sleeps, so there is nothing to wake).
            if let Some(b) = self.pw.bodies.get_mut(self.bodies[i]) {
                let h = l.headings[i].angle();
                let mid = h + 0.5 * omega * dt;
                b.set_linvel(rapier2d::math::Vector::new(mid.cos(), mid.sin()) * v, false);
                l.headings[i] = Rotation::new(h + omega * dt);
            }
            return;
        }
        if let Some(b) = self.pw.bodies.get_mut(self.bodies[i]) {
            let h = b.rotation().angle();
            let mid = h + 0.5 * omega * dt;
            b.set_linvel(rapier2d::math::Vector::new(mid.cos(), mid.sin()) * v, true);
            b.set_rotation(Rotation::new(h + omega * dt), true);
        }
    }

    /// Advance the physics by one substep.
    pub fn step(&mut self) {
        self.pw.step();
        if self.large.is_some() {
            self.collect_touches();
        }
    }

    /// The large-swarm form's touch table: every robot's touches of this substep, found from
    /// the fixed colliders' contact pairs, in the order [`World::touches`] gives them.
    fn collect_touches(&mut self) {
        let Some(mut l) = self.large.take() else { return };
        l.scratch.clear();
        for &fixed in &l.fixed {
            for pair in self.pw.narrow_phase.contact_pairs_with(fixed) {
                let robot = if pair.collider1 == fixed { pair.collider2 } else { pair.collider1 };
                let Some(rc) = self.pw.colliders.get(robot) else { continue };
                if rc.user_data & TAG_MASK != TAG_ROBOT {
                    continue;
                }
                let i = (rc.user_data & ((1u128 << 64) - 1)) as usize;
                let Some(body) = self.pw.bodies.get(self.bodies[i]) else { continue };
                if let Some(t) = self.touch(body.translation(), robot, pair) {
                    l.scratch.push((i, t));
                }
            }
        }
        l.scratch.sort_by(|a, b| {
            a.0.cmp(&b.0).then(a.1.gap.total_cmp(&b.1.gap)).then(a.1.obstacle.cmp(&b.1.obstacle))
        });
        l.touches.clear();
        let mut k = 0;
        for i in 0..self.bodies.len() {
            l.start[i] = l.touches.len();
            while k < l.scratch.len() && l.scratch[k].0 == i {
                l.touches.push(l.scratch[k].1);
                k += 1;
            }
        }
        l.start[self.bodies.len()] = l.touches.len();
        self.large = Some(l);
    }

    /// The touch of the robot with collider `me` (body centre `centre`) in contact pair
    /// `pair`, when the other collider is fixed and within the contact tolerance.
    fn touch(&self, centre: rapier2d::math::Vector, me: ColliderHandle, pair: &ContactPair) -> Option<Touch> {
        let other = if pair.collider1 == me { pair.collider2 } else { pair.collider1 };
        let oc = self.pw.colliders.get(other)?;
        let id = decode(oc.user_data)?;
        // The gap is measured geometrically (projection of the centre onto the obstacle),
        // not read from the manifold, whose points may be recycled from an earlier pose.
        let proj = oc.shape().project_point(oc.position(), centre, true);
        let d = centre - proj.point;
        let len = d.length();
        let gap = if proj.is_inside { -len - self.radius } else { len - self.radius };
        if gap > self.tolerance {
            return None;
        }
        let normal = if !proj.is_inside && len > 1e-9 {
            d / len
        } else {
            // Centre inside the obstacle (deep penetration): the manifold's normal points
            // from collider1 to collider2.
            let n = pair.manifolds().first().map_or(rapier2d::math::Vector::X, |m| m.data.normal);
            if pair.collider1 == me { -n } else { n }
        };
        Some(Touch { obstacle: id, point: vec_to_na(proj.point), normal: vec_to_na(normal), gap })
    }

    /// The fixed colliders robot `i` touches now (gap ≤ the scenario's contact tolerance),
    /// nearest first, appended to `out`.
    pub fn touches(&self, i: usize, out: &mut Vec<Touch>) {
        if let Some(l) = &self.large {
            out.extend_from_slice(&l.touches[l.start[i]..l.start[i + 1]]);
            return;
        }
        let start = out.len();
        let Some(body) = self.pw.bodies.get(self.bodies[i]) else { return };
        let centre = body.translation();
        let me = self.colliders[i];
        for pair in self.pw.narrow_phase.contact_pairs_with(me) {
            if let Some(t) = self.touch(centre, me, pair) {
                out.push(t);
            }
        }
        out[start..].sort_by(|a, b| a.gap.total_cmp(&b.gap).then(a.obstacle.cmp(&b.obstacle)));
    }

    /// Whether robot `i`'s centre is finite and inside the field (with `margin` m of slack).
    pub fn inside_field(&self, i: usize, margin: Real) -> bool {
        let (p, h) = self.pose(i);
        p.x.is_finite()
            && p.y.is_finite()
            && h.is_finite()
            && p.x >= -margin
            && p.y >= -margin
            && p.x <= self.width + margin
            && p.y <= self.height + margin
    }
}
