//! The tables of the scenario schema (documented in [`crate::scenario`]): the field, the
//! start area, the goal, the robots, the physics, the obstacles and a generated field's
//! provenance, with their defaults, and the obstacles' geometry.

use rapier2d::math::{Pose, Rotation};
use rapier2d::parry::shape::SharedShape;
use serde::{Deserialize, Serialize};
use sph_core::math::Real;

use crate::convert::vec_from_array;
use crate::profile::ProfileName;

pub use crate::robot::ROBOT_RADIUS;

/// Exact-length arrays: serde's `[T; 2]` reads the first two elements of a longer array and
/// drops the rest, which would accept `point = [0.75, 0.45, 99.0]`; these refuse it.
mod exact {
    use core::fmt;

    use serde::de::{Deserializer, Error, IgnoredAny, SeqAccess, Visitor};
    use sph_core::math::Real;

    /// One `[x, y]` pair.
    struct PairVisitor;

    impl<'de> Visitor<'de> for PairVisitor {
        type Value = [Real; 2];

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("an array of exactly 2 numbers [x, y]")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[Real; 2], A::Error> {
            let x: Real = seq.next_element()?.ok_or_else(|| Error::invalid_length(0, &self))?;
            let y: Real = seq.next_element()?.ok_or_else(|| Error::invalid_length(1, &self))?;
            let mut n = 2;
            while seq.next_element::<IgnoredAny>()?.is_some() {
                n += 1;
            }
            if n > 2 {
                return Err(Error::invalid_length(n, &self));
            }
            Ok([x, y])
        }
    }

    /// An `[x, y]` pair of exactly two numbers.
    pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[Real; 2], D::Error> {
        d.deserialize_seq(PairVisitor)
    }

    struct Pair(#[allow(dead_code)] [Real; 2]);

    impl<'de> serde::Deserialize<'de> for Pair {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Pair, D::Error> {
            pair(d).map(Pair)
        }
    }

    /// A list of `[x, y]` pairs, each of exactly two numbers.
    pub fn pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[Real; 2]>, D::Error> {
        let v: Vec<Pair> = serde::Deserialize::deserialize(d)?;
        Ok(v.into_iter().map(|p| p.0).collect())
    }
}

/// The `[generated]` table: where a generated field came from and what the generator knows
/// about it ([`crate::fieldgen`], docs/fields.md). Absent in hand-written files; nothing in
/// the simulator reads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Generated {
    /// The family (`walls`, `pockets`, `forest`, `maze`, `mixed`).
    pub family: String,
    /// The generator seed: the same family, seed and `generator_version` give the same file.
    pub seed: u64,
    /// [`crate::fieldgen::GENERATOR_VERSION`] of the generator that wrote the file.
    pub generator_version: u32,
    /// Whether the straight segment from the start area's centre to the goal point passes
    /// within the robot radius of an obstacle ([`crate::fieldgen::needs_retreat`]).
    pub needs_retreat: bool,
    /// Length of the configuration-space shortest path from the start area's centre into the
    /// goal disc, m ([`crate::fieldgen::shortest_path`]).
    pub shortest_path_m: f64,
    /// The values drawn for this field (family-specific keys, documented in docs/fields.md).
    #[serde(default)]
    pub params: toml::Table,
}

/// The field: the walled rectangle `[0, width] × [0, height]`, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Field {
    /// Width (x extent), m. Paper: 0.9 in simulation, 0.6 × 0.8 on the real mat.
    pub width: Real,
    /// Height (y extent), m.
    pub height: Real,
    /// Thickness of the four boundary walls, placed outside the field, m. Default 0.05: thick
    /// enough that nothing can tunnel through at toio speeds.
    #[serde(default = "default_wall")]
    pub wall_thickness: Real,
}

fn default_wall() -> Real {
    0.05
}

/// The start rectangle, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartArea {
    /// Lower-left corner.
    #[serde(deserialize_with = "exact::pair")]
    pub min: [Real; 2],
    /// Upper-right corner.
    #[serde(deserialize_with = "exact::pair")]
    pub max: [Real; 2],
}

/// The goal point and the success test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// The goal point `q_ref`, m.
    #[serde(deserialize_with = "exact::pair")]
    pub point: [Real; 2],
    /// Success radius around `point` for every robot's body centre, m (paper: 0.15).
    #[serde(default = "default_goal_radius")]
    pub radius: Real,
    /// Success needs every robot's observed speed at or below this, m/s (paper: 0.1).
    #[serde(default = "default_speed_threshold")]
    pub speed_threshold: Real,
}

fn default_goal_radius() -> Real {
    0.15
}
fn default_speed_threshold() -> Real {
    0.1
}

/// The robots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Robots {
    /// Number of robots (paper: 8).
    pub count: usize,
    /// The robot model used unless the command line overrides it.
    pub profile: ProfileName,
    /// Smallest centre-to-centre distance at placement, m (docs/paper-notes.md §2.1: 0.05, so the 45 mm
    /// caps do not overlap).
    pub min_spacing: Real,
    /// Smallest distance from a centre to the start rectangle's edges, m (docs/paper-notes.md §2.1:
    /// one cap radius, 0.0225).
    pub edge_margin: Real,
    /// Override the profile's `compensate` (latency compensation on or off; see
    /// [`crate::profile`]). Absent: the profile's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compensate: Option<bool>,
    /// Override the profile's `nominal_latency`, s (≥ 0): the latency the compensator of every
    /// controller is configured with. Absent: the profile's (toio 0.15, ideal 0).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nominal_latency: Option<Real>,
}

impl Default for Robots {
    fn default() -> Self {
        Robots {
            count: 8,
            profile: ProfileName::Ideal,
            min_spacing: 0.05,
            edge_margin: ROBOT_RADIUS,
            compensate: None,
            nominal_latency: None,
        }
    }
}

/// Contact and integration parameters. The paper states none of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsParams {
    /// Coulomb friction coefficient between a robot's cap and an obstacle or wall. Default
    /// 0.5 \[S\]: docs/paper-notes.md §2.1 proposes 0.5; dry plastic on plastic/wood is typically 0.3–0.6
    /// in engineering friction tables \[M\]. docs/paper-notes.md §5.7 asks how results move with it.
    pub friction: Real,
    /// Coulomb friction coefficient between two robots' caps. Default 0.5 \[S\], the same
    /// reasoning (both caps are 3-D printed plastic).
    pub robot_friction: Real,
    /// Restitution of every contact. Default 0 (docs/paper-notes.md §2.1: the robots do not bounce).
    pub restitution: Real,
    /// Physics substeps per 0.1 s control cycle. Default 6 (16.7 ms substeps): a robot at the
    /// wheel limit (0.324 m/s) moves 5.4 mm per substep, far less than a 2 cm wall (see the
    /// tunnelling test), and the 0.15 s toio latency is a whole number (9) of substeps; what
    /// more substeps cost: docs/simulator.md.
    pub substeps: u32,
    /// Rapier solver iterations per substep. Default 4 (Rapier's default).
    pub solver_iterations: u32,
    /// Largest gap between a cap and an obstacle still counted as touching, m. Default
    /// 0.0005 (0.5 mm): Rapier keeps resting contacts within its slop (0.5 mm at our
    /// `length_unit`).
    pub contact_tolerance: Real,
    /// Mass of one robot, kg. Default 0.033: a toio Core Cube with its cap (toio spec: about
    /// 33 g, see docs/toio-notes.md §10 \[M\]). Only robot–robot pushing depends on it.
    pub robot_mass: Real,
}

impl Default for PhysicsParams {
    fn default() -> Self {
        PhysicsParams {
            friction: 0.5,
            robot_friction: 0.5,
            restitution: 0.0,
            substeps: 6,
            solver_iterations: 4,
            contact_tolerance: 0.0005,
            robot_mass: 0.033,
        }
    }
}

/// The `[formation]` table: the robots form a shape instead of gathering in the goal disc
/// (module [`crate::formation`], docs/formation.md). With it, the goal's `point` and `radius`
/// are not part of the success test; its `speed_threshold` is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Formation {
    /// The shape, sampled into one target per robot.
    pub shape: Shape,
    /// Which robot goes to which target. Default `dynamic`.
    #[serde(default)]
    pub assignment: Assignment,
    /// A target is occupied while a robot's body centre is within this distance of it, m.
    /// Default the robot radius (0.0225): the cap then covers the target.
    #[serde(default = "default_tolerance")]
    pub tolerance: Real,
    /// Success needs this fraction of the reachable targets occupied (and every robot slower
    /// than `goal.speed_threshold`). Default 0.95.
    #[serde(default = "default_success_fraction")]
    pub success_fraction: Real,
    /// What the assignment does with a target the swarm finds blocked: a robot held against
    /// its own recorded contact just short of it. Default `relocate`.
    #[serde(default)]
    pub blocked_targets: BlockedTargets,
}

fn default_tolerance() -> Real {
    ROBOT_RADIUS
}
fn default_success_fraction() -> Real {
    0.95
}

/// The shape of a formation (`[formation.shape]`), m. Text is not a shape type: no glyph
/// source is part of the project (docs/formation.md); a letter is drawn as an outline or a
/// polygon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// Explicit targets, exactly one per robot.
    Points {
        /// The targets, m.
        #[serde(deserialize_with = "exact::pairs")]
        points: Vec<[Real; 2]>,
    },
    /// A filled region (a simple polygon, convex or not, either winding): one target per
    /// robot on a hexagonal lattice whose spacing follows from the robot count.
    Polygon {
        /// The vertices, m, in order around the region.
        #[serde(deserialize_with = "exact::pairs")]
        points: Vec<[Real; 2]>,
    },
    /// Targets evenly along a polyline.
    Outline {
        /// The polyline's vertices, m.
        #[serde(deserialize_with = "exact::pairs")]
        points: Vec<[Real; 2]>,
        /// Also join the last point to the first (then no target repeats at the join).
        #[serde(default)]
        closed: bool,
    },
    /// Text in the public-domain 8 × 8 bitmap font of the `font8x8` crate (printable ASCII),
    /// filled like a polygon: the lit pixels are the region.
    Text {
        /// The characters, left to right.
        text: String,
        /// Bottom-left corner of the first character's cell, m.
        #[serde(deserialize_with = "exact::pair")]
        origin: [Real; 2],
        /// Height of a character cell (8 font pixels), m; each character advances by the same
        /// width.
        height: Real,
    },
}

/// How robots are matched to targets ([`crate::formation::assign`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Assignment {
    /// Once, at the start: the matching with the least sum of squared distances from the
    /// measured start positions.
    Hungarian,
    /// Robot `i` goes to target `i` (the shape's sample order).
    Fixed,
    /// The default: as `hungarian`, and solved again from the measured positions every
    /// [`REASSIGN_EVERY`](crate::formation::REASSIGN_EVERY) control cycles, so that robots
    /// held back trade targets with those that got ahead, as the swarm interfaces re-solve
    /// theirs (docs/formation.md measures both).
    #[default]
    Dynamic,
}

/// What a formation does with a target its robot finds blocked
/// ([`crate::formation::blocked`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BlockedTargets {
    /// The default: the target moves to the nearest free place, so the robot given it stops
    /// pressing against the obstacle and stops standing on the targets of others.
    #[default]
    Relocate,
    /// Every target stays where the shape put it (the behaviour before the rule).
    Keep,
}

/// A fixed obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Obstacle {
    /// A disc.
    Circle {
        /// Centre, m.
        #[serde(deserialize_with = "exact::pair")]
        centre: [Real; 2],
        /// Radius, m.
        radius: Real,
    },
    /// A rectangle, optionally rotated about its centre.
    Box {
        /// Centre, m.
        #[serde(deserialize_with = "exact::pair")]
        centre: [Real; 2],
        /// Full width and height before rotation, m.
        #[serde(deserialize_with = "exact::pair")]
        size: [Real; 2],
        /// Counter-clockwise rotation, degrees.
        #[serde(default)]
        angle_deg: Real,
    },
    /// A convex polygon (either winding).
    Polygon {
        /// The vertices, m, in order around the polygon.
        #[serde(deserialize_with = "exact::pairs")]
        points: Vec<[Real; 2]>,
    },
    /// A polyline with thickness: each segment becomes a rectangle `thickness` wide, extended
    /// by `thickness / 2` past both ends so consecutive segments join without a gap.
    Chain {
        /// The polyline's vertices, m.
        #[serde(deserialize_with = "exact::pairs")]
        points: Vec<[Real; 2]>,
        /// Wall thickness, m.
        thickness: Real,
        /// Also join the last point to the first.
        #[serde(default)]
        closed: bool,
    },
}

impl Obstacle {
    /// The obstacle as physics shapes, each with its pose.
    ///
    /// # Errors
    /// A polygon that is not convex or degenerate. [`Scenario::validate`](super::Scenario::validate) checks this first.
    pub fn shapes(&self) -> Result<Vec<(Pose, SharedShape)>, String> {
        match self {
            Obstacle::Circle { centre, radius } => {
                Ok(vec![(Pose::from_translation(vec_from_array(*centre)), SharedShape::ball(*radius))])
            }
            Obstacle::Box { centre, size, angle_deg } => Ok(vec![(
                Pose::from_parts(vec_from_array(*centre), Rotation::new(angle_deg.to_radians())),
                SharedShape::cuboid(0.5 * size[0], 0.5 * size[1]),
            )]),
            Obstacle::Polygon { points } => {
                let pts = convex_ccw(points)?;
                let shape = SharedShape::convex_polyline(pts)
                    .ok_or_else(|| "a convex polygon with non-zero area".to_owned())?;
                Ok(vec![(Pose::identity(), shape)])
            }
            Obstacle::Chain { points, thickness, closed } => {
                let mut out = Vec::new();
                let n = points.len();
                let segs = if *closed { n } else { n.saturating_sub(1) };
                for k in 0..segs {
                    let a = vec_from_array(points[k]);
                    let b = vec_from_array(points[(k + 1) % n]);
                    let d = b - a;
                    let len = d.length();
                    if len <= 0.0 {
                        return Err(format!("distinct consecutive points (points[{k}] repeats)"));
                    }
                    let angle = d.y.atan2(d.x);
                    out.push((
                        Pose::from_parts((a + b) * 0.5, Rotation::new(angle)),
                        SharedShape::cuboid(0.5 * (len + thickness), 0.5 * thickness),
                    ));
                }
                Ok(out)
            }
        }
    }

    /// The obstacle's outline as closed polygons (for plotting), m. A circle is sampled with
    /// `circle_segments` vertices.
    pub fn outlines(&self, circle_segments: usize) -> Vec<Vec<[Real; 2]>> {
        let Ok(shapes) = self.shapes() else { return Vec::new() };
        let mut out = Vec::new();
        for (pose, shape) in shapes {
            if let Some(b) = shape.as_ball() {
                let c = pose.translation;
                out.push(
                    (0..circle_segments)
                        .map(|k| {
                            let t = k as Real / circle_segments as Real * 2.0 * sph_core::math::PI;
                            [c.x + b.radius * t.cos(), c.y + b.radius * t.sin()]
                        })
                        .collect(),
                );
            } else if let Some(c) = shape.as_cuboid() {
                let h = c.half_extents;
                let corners = [(-h.x, -h.y), (h.x, -h.y), (h.x, h.y), (-h.x, h.y)];
                out.push(
                    corners
                        .iter()
                        .map(|&(x, y)| {
                            let p = pose.transform_point(rapier2d::math::Vector::new(x, y));
                            [p.x, p.y]
                        })
                        .collect(),
                );
            } else if let Some(p) = shape.as_convex_polygon() {
                out.push(
                    p.points()
                        .iter()
                        .map(|&q| {
                            let q = pose.transform_point(q);
                            [q.x, q.y]
                        })
                        .collect(),
                );
            }
        }
        out
    }
}

/// Check convexity and return the vertices counter-clockwise.
pub(super) fn convex_ccw(points: &[[Real; 2]]) -> Result<Vec<rapier2d::math::Vector>, String> {
    if points.len() < 3 {
        return Err(format!("at least 3 points, got {}", points.len()));
    }
    let mut pts: Vec<_> = points.iter().map(|p| vec_from_array(*p)).collect();
    let n = pts.len();
    let area2: Real = (0..n).map(|k| pts[k].perp_dot(pts[(k + 1) % n])).sum();
    if area2.abs() < 1e-10 {
        return Err("a convex polygon with non-zero area".to_owned());
    }
    if area2 < 0.0 {
        pts.reverse();
    }
    // Turning one way at every vertex is not enough: a star (pentagram) does too, winding
    // twice. A simple convex polygon's exterior angles sum to exactly one turn, 2π rad.
    let mut turning = 0.0;
    for k in 0..n {
        let a = pts[k];
        let b = pts[(k + 1) % n];
        let c = pts[(k + 2) % n];
        let (u, v) = (b - a, c - b);
        if u.perp_dot(v) < -1e-9 {
            return Err("a convex polygon (the points turn both ways)".to_owned());
        }
        turning += u.perp_dot(v).atan2(u.dot(v));
    }
    if turning > 3.0 * sph_core::math::PI {
        return Err(format!(
            "a simple convex polygon (the points wind {:.0} times around it, crossing their own edges)",
            turning / (2.0 * sph_core::math::PI)
        ));
    }
    Ok(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_winding_and_convexity() {
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).is_ok());
        assert!(convex_ccw(&[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]).is_ok());
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]]).is_err());
        assert!(convex_ccw(&[[0.0, 0.0], [1.0, 0.0]]).is_err());
        // A pentagram turns one way at every vertex but crosses itself.
        let star: Vec<[Real; 2]> = (0..5)
            .map(|k| {
                let t = (k * 2) as Real * 2.0 * sph_core::math::PI / 5.0;
                [t.cos(), t.sin()]
            })
            .collect();
        assert!(convex_ccw(&star).unwrap_err().contains("simple convex"));
    }
}
