//! Validation of a scenario: every rule of the schema, each error naming the file, the key
//! and what was expected; and the goal-capacity rule ([`GoalCapacity`]) it applies.

use rapier2d::math::Pose;
use rapier2d::parry::query;
use rapier2d::parry::shape::Cuboid;
use sph_core::math::Real;

use super::schema::convex_ccw;
use super::{Obstacle, ROBOT_RADIUS, Scenario};
use crate::convert::vec_from_array;
use crate::error::SimError;
use crate::fieldgen::search::Grid;
use crate::limits::{MAX_OBSTACLES, MAX_POINTS_PER_OBSTACLE, MAX_ROBOTS, MAX_TIME_LIMIT_S};

/// Density of the densest packing of equal discs in the plane (hexagonal, π/(2√3) ≈ 0.9069):
/// at most `0.9069 · A / (π r²)` body centres at spacing `2r` fit a region of area `A` (up to
/// the region's boundary). Used by the goal-capacity rule, see [`GoalCapacity`].
pub const GOAL_PACKING_DENSITY: Real = 0.9069;

/// Safety factor of the goal-capacity rule: a swarm held by its controller does not reach the
/// hexagonal packing (its robots keep the controller's own spacing and jostle), so only 0.75
/// of it is counted. With it, a 0.15 m goal disc (the paper's) holds 30 robots, and 40 do not fit.
pub const GOAL_PACKING_SAFETY: Real = 0.75;

/// How many robots the goal disc can hold ([`Scenario::goal_capacity`]).
///
/// The success test wants every robot's body *centre* within `goal.radius` of the goal point,
/// so the region counted is the set of centre positions in the disc that a robot can occupy:
/// at least [`ROBOT_RADIUS`] from every obstacle and from the field's walls (the caps may stick
/// out of the disc). Its area `A` is estimated on a grid of 120 × 120 cells over the disc, and
///
/// `robots = max(1, ⌊GOAL_PACKING_SAFETY · GOAL_PACKING_DENSITY · A / (π ROBOT_RADIUS²)⌋)`
///
/// (0 when no centre position is free). An empty disc of radius R therefore holds
/// `⌊0.68 · (R / 0.0225)²⌋` robots: 30 at the paper's 0.15 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalCapacity {
    /// Area of the disc, m².
    pub disc_area_m2: Real,
    /// Area of the free centre positions in the disc, m².
    pub free_area_m2: Real,
    /// Robots the disc holds by the rule above.
    pub robots: usize,
}

/// The smallest goal radius, m, whose *empty* disc holds `count` robots by the rule of
/// [`GoalCapacity`] (rounded up to the millimetre).
pub fn min_goal_radius(count: usize) -> Real {
    let r = ROBOT_RADIUS * (count as Real / (GOAL_PACKING_SAFETY * GOAL_PACKING_DENSITY)).sqrt();
    (r * 1000.0).ceil() / 1000.0
}

impl Scenario {
    /// Check every rule of the schema. Called by the loaders; call it again after editing a
    /// scenario in code.
    ///
    /// # Errors
    /// [`SimError::Scenario`] naming `origin`, the key and what was expected.
    pub fn validate(&self, origin: &str) -> Result<(), SimError> {
        let err = |key: &str, msg: String| Err(SimError::scenario(origin, key, msg));
        let pos = |key: &str, v: Real, unit: &str| -> Result<(), SimError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::scenario(origin, key, format!("expected a number > 0 {unit}, got {v}")))
            }
        };
        let nonneg = |key: &str, v: Real, unit: &str| -> Result<(), SimError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SimError::scenario(origin, key, format!("expected a number ≥ 0 {unit}, got {v}")))
            }
        };
        let f = &self.field;
        pos("field.width", f.width, "m")?;
        pos("field.height", f.height, "m")?;
        pos("field.wall_thickness", f.wall_thickness, "m")?;
        pos("time_limit", self.time_limit, "s")?;
        if self.time_limit > MAX_TIME_LIMIT_S {
            return err(
                "time_limit",
                format!(
                    "expected at most {MAX_TIME_LIMIT_S} s (one day of simulated time, sph_sim::limits::MAX_TIME_LIMIT_S), got {}",
                    self.time_limit
                ),
            );
        }
        if self.robots.count > MAX_ROBOTS {
            return err(
                "robots.count",
                format!(
                    "expected at most {MAX_ROBOTS} robots (the memory limit sph_sim::limits::MAX_ROBOTS, docs/reliability.md), got {}",
                    self.robots.count
                ),
            );
        }
        if self.obstacles.len() > MAX_OBSTACLES {
            return err(
                "obstacles",
                format!(
                    "expected at most {MAX_OBSTACLES} obstacles (the memory limit sph_sim::limits::MAX_OBSTACLES, docs/reliability.md), got {}",
                    self.obstacles.len()
                ),
            );
        }
        let inside = |p: [Real; 2]| p[0] >= 0.0 && p[0] <= f.width && p[1] >= 0.0 && p[1] <= f.height;
        for (key, p) in
            [("start.min", self.start.min), ("start.max", self.start.max), ("goal.point", self.goal.point)]
        {
            if !(p[0].is_finite() && p[1].is_finite() && inside(p)) {
                return err(
                    key,
                    format!(
                        "expected a point inside the field [0, {}] × [0, {}] m, got {p:?}",
                        f.width, f.height
                    ),
                );
            }
        }
        if self.start.max[0] <= self.start.min[0] || self.start.max[1] <= self.start.min[1] {
            return err(
                "start.max",
                format!(
                    "expected each coordinate greater than start.min {:?}, got {:?}",
                    self.start.min, self.start.max
                ),
            );
        }
        pos("goal.radius", self.goal.radius, "m")?;
        pos("goal.speed_threshold", self.goal.speed_threshold, "m/s")?;
        let r = &self.robots;
        if r.count == 0 {
            return err("robots.count", "expected at least 1 robot, got 0".to_owned());
        }
        pos("robots.min_spacing", r.min_spacing, "m")?;
        // Closer centres would place overlapping caps: the trial would start in contact.
        if r.min_spacing < 2.0 * ROBOT_RADIUS {
            return err(
                "robots.min_spacing",
                format!(
                    "expected at least the robot diameter {} m (closer centres overlap), got {}",
                    2.0 * ROBOT_RADIUS,
                    r.min_spacing
                ),
            );
        }
        nonneg("robots.edge_margin", r.edge_margin, "m")?;
        if let Some(l) = r.nominal_latency {
            nonneg("robots.nominal_latency", l, "s")?;
        }
        let p = &self.physics;
        nonneg("physics.friction", p.friction, "")?;
        nonneg("physics.robot_friction", p.robot_friction, "")?;
        if !(p.restitution.is_finite() && (0.0..=1.0).contains(&p.restitution)) {
            return err("physics.restitution", format!("expected a number in [0, 1], got {}", p.restitution));
        }
        if p.substeps == 0 || p.substeps > 1000 {
            return err(
                "physics.substeps",
                format!("expected 1..=1000 substeps per control cycle, got {}", p.substeps),
            );
        }
        if p.solver_iterations == 0 || p.solver_iterations > 100 {
            return err(
                "physics.solver_iterations",
                format!("expected 1..=100, got {}", p.solver_iterations),
            );
        }
        nonneg("physics.contact_tolerance", p.contact_tolerance, "m")?;
        pos("physics.robot_mass", p.robot_mass, "kg")?;

        // Room for the robots: the usable rectangle for centres must hold `count` points at
        // `min_spacing`. A hexagonal packing bounds what is possible; random sequential
        // placement jams well below it, so also require the area-based RSA bound (coverage
        // ≤ 0.4 of the usable area by discs of diameter `min_spacing`, under the ≈ 0.547
        // jamming coverage of random sequential adsorption).
        let uw = self.start.max[0] - self.start.min[0] - 2.0 * r.edge_margin;
        let uh = self.start.max[1] - self.start.min[1] - 2.0 * r.edge_margin;
        if uw < 0.0 || uh < 0.0 {
            return err(
                "start",
                format!(
                    "start area too small: it must be wider and taller than 2 × robots.edge_margin = {} m",
                    2.0 * r.edge_margin
                ),
            );
        }
        let s = r.min_spacing;
        let hex_capacity =
            ((uw / s).floor() as usize + 1).saturating_mul((uh / (s * 0.866_025_4)).floor() as usize + 1);
        let rsa_capacity = (0.4 * (uw + s) * (uh + s) / (sph_core::math::PI * 0.25 * s * s)).floor() as usize;
        let capacity = hex_capacity.min(rsa_capacity.max(1));
        if r.count > capacity {
            return err(
                "robots.count",
                format!(
                    "start area too small for {} robots at {} m spacing: the usable {:.3} × {:.3} m holds at most {} by random placement",
                    r.count,
                    s,
                    uw.max(0.0),
                    uh.max(0.0),
                    capacity
                ),
            );
        }

        let start_shape = Cuboid::new(rapier2d::math::Vector::new(
            0.5 * (self.start.max[0] - self.start.min[0]),
            0.5 * (self.start.max[1] - self.start.min[1]),
        ));
        let start_pose = Pose::from_translation(vec_from_array([
            0.5 * (self.start.min[0] + self.start.max[0]),
            0.5 * (self.start.min[1] + self.start.max[1]),
        ]));
        let goal_point = vec_from_array(self.goal.point);
        for (k, o) in self.obstacles.iter().enumerate() {
            let key = |field: &str| format!("obstacles[{k}].{field}");
            match o {
                Obstacle::Circle { centre, radius } => {
                    finite_point(origin, &key("centre"), *centre)?;
                    pos(&key("radius"), *radius, "m")?;
                }
                Obstacle::Box { centre, size, angle_deg } => {
                    finite_point(origin, &key("centre"), *centre)?;
                    pos(&format!("{}[0]", key("size")), size[0], "m")?;
                    pos(&format!("{}[1]", key("size")), size[1], "m")?;
                    if !angle_deg.is_finite() {
                        return err(
                            &key("angle_deg"),
                            format!("expected a finite angle in degrees, got {angle_deg}"),
                        );
                    }
                }
                Obstacle::Polygon { points } | Obstacle::Chain { points, .. }
                    if points.len() > MAX_POINTS_PER_OBSTACLE =>
                {
                    return err(
                        &key("points"),
                        format!(
                            "expected at most {MAX_POINTS_PER_OBSTACLE} points (sph_sim::limits::MAX_POINTS_PER_OBSTACLE), got {}",
                            points.len()
                        ),
                    );
                }
                Obstacle::Polygon { points } => {
                    for (i, p) in points.iter().enumerate() {
                        finite_point(origin, &format!("{}[{i}]", key("points")), *p)?;
                    }
                    convex_ccw(points)
                        .map_err(|m| SimError::scenario(origin, key("points"), format!("expected {m}")))?;
                }
                Obstacle::Chain { points, thickness, .. } => {
                    pos(&key("thickness"), *thickness, "m")?;
                    if points.len() < 2 {
                        return err(
                            &key("points"),
                            format!("expected at least 2 points, got {}", points.len()),
                        );
                    }
                    for (i, p) in points.iter().enumerate() {
                        finite_point(origin, &format!("{}[{i}]", key("points")), *p)?;
                    }
                }
            }
            let shapes =
                o.shapes().map_err(|m| SimError::scenario(origin, key("points"), format!("expected {m}")))?;
            for (pose, shape) in &shapes {
                let hits = |p2: &Pose, s2: &dyn rapier2d::parry::shape::Shape| {
                    query::intersection_test(pose, shape.as_ref(), p2, s2)
                        .map(|i| i.intersecting)
                        .unwrap_or(true)
                };
                if hits(&start_pose, &start_shape) {
                    return err(
                        &format!("obstacles[{k}]"),
                        format!(
                            "expected obstacles clear of the start area {:?}–{:?}, but this one overlaps it",
                            self.start.min, self.start.max
                        ),
                    );
                }
                let to_goal = shape.distance_to_point(pose, goal_point, true);
                if to_goal < ROBOT_RADIUS {
                    return err(
                        &format!("obstacles[{k}]"),
                        format!(
                            "expected the goal point {:?} free for a robot (no obstacle within the robot radius {ROBOT_RADIUS} m of it; an obstacle may overlap the rest of the goal disc), but this one is {:.4} m from it",
                            self.goal.point, to_goal
                        ),
                    );
                }
            }
        }
        let [gx, gy] = self.goal.point;
        let to_edge = gx.min(gy).min(f.width - gx).min(f.height - gy);
        if to_edge < ROBOT_RADIUS {
            return err(
                "goal.point",
                format!(
                    "expected the goal point at least the robot radius {ROBOT_RADIUS} m from the field's edges, got {to_edge:.4} m"
                ),
            );
        }
        // A formation's robots spread over its shape: the goal disc need not hold them.
        let cap = self.goal_capacity()?;
        if self.formation.is_none() && r.count > cap.robots {
            return err(
                "goal.radius",
                format!(
                    "goal disc too small for robots.count = {} robots: its free part for body centres ({:.4} m² of the {:.4} m² disc of radius {} m, after obstacles and field walls grown by the robot radius {ROBOT_RADIUS} m) holds at most {} (hexagonal density {GOAL_PACKING_DENSITY} × safety {GOAL_PACKING_SAFETY}); expected a goal.radius of at least {:.3} m for {} robots on an empty disc, or fewer robots",
                    r.count,
                    cap.free_area_m2,
                    cap.disc_area_m2,
                    self.goal.radius,
                    cap.robots,
                    min_goal_radius(r.count),
                    r.count
                ),
            );
        }
        if let Some(gen_) = &self.generated {
            if gen_.family.is_empty() {
                return err("generated.family", "expected a family name, got an empty string".to_owned());
            }
            if !(gen_.shortest_path_m.is_finite() && gen_.shortest_path_m >= 0.0) {
                return err(
                    "generated.shortest_path_m",
                    format!("expected a length ≥ 0 m, got {}", gen_.shortest_path_m),
                );
            }
        }
        for (name, table) in &self.controllers {
            let key = format!("controllers.{name}");
            let kind: sph_core::registry::ControllerKind = name.parse().map_err(|_| {
                SimError::scenario(
                    origin,
                    &key,
                    format!("expected a controller name (one of {}), got `{name}`", controller_names()),
                )
            })?;
            crate::controllers::resolve_params(kind, Some(table))
                .map_err(|m| SimError::scenario(origin, &key, m))?;
        }
        if let Some(f) = &self.formation {
            crate::formation::validate(self, f, origin)?;
        }
        Ok(())
    }
}

impl Scenario {
    /// How many robots the goal disc holds, after the obstacles and walls that overlap it (the
    /// rule is in [`GoalCapacity`]). [`Scenario::validate`] refuses `robots.count` above it.
    ///
    /// # Errors
    /// [`SimError::Scenario`] for an obstacle without a shape (a non-convex polygon).
    pub fn goal_capacity(&self) -> Result<GoalCapacity, SimError> {
        const N: usize = 120;
        let radius = self.goal.radius;
        let [gx, gy] = self.goal.point;
        let cell = 2.0 * radius / N as Real;
        let mut grid = Grid::new(gx - radius, gy - radius, cell, N, N);
        grid.block_field_edges(self.field.width, self.field.height, ROBOT_RADIUS);
        grid.block_shapes(&self.obstacle_shapes()?, ROBOT_RADIUS);
        let g = vec_from_array(self.goal.point);
        let mut free = 0usize;
        for j in 0..N {
            for i in 0..N {
                if !grid.blocked[j * N + i] && (grid.centre(i, j) - g).length() <= radius {
                    free += 1;
                }
            }
        }
        let free_area_m2 = free as Real * cell * cell;
        let robot_area = sph_core::math::PI * ROBOT_RADIUS * ROBOT_RADIUS;
        let fit = (GOAL_PACKING_SAFETY * GOAL_PACKING_DENSITY * free_area_m2 / robot_area).floor() as usize;
        Ok(GoalCapacity {
            disc_area_m2: sph_core::math::PI * radius * radius,
            free_area_m2,
            robots: if free == 0 { 0 } else { fit.max(1) },
        })
    }
}

fn controller_names() -> String {
    sph_core::registry::ControllerKind::EVERY.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
}

fn finite_point(origin: &str, key: &str, p: [Real; 2]) -> Result<(), SimError> {
    if p[0].is_finite() && p[1].is_finite() {
        Ok(())
    } else {
        Err(SimError::scenario(origin, key, format!("expected a finite point [x, y] in m, got {p:?}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1.5 m field whose 0.48 m start square holds 47 robots; the goal disc (radius 0.15 m)
    /// at (0.9, 0.9), `extra` appended (obstacles).
    fn field(count: usize, extra: &str) -> Result<Scenario, SimError> {
        let text = format!(
            "name = \"t\"\nfield = {{ width = 1.5, height = 1.5 }}\nstart = {{ min = [0.02, 0.02], max = [0.50, 0.50] }}\n\
             goal = {{ point = [0.9, 0.9] }}\nrobots = {{ count = {count} }}\n{extra}"
        );
        Scenario::from_toml_str(&text, "t.toml")
    }

    fn circle(x: Real, y: Real, r: Real) -> String {
        format!("[[obstacles]]\ntype = \"circle\"\ncentre = [{x}, {y}]\nradius = {r}\n")
    }

    #[test]
    fn an_obstacle_may_overlap_the_goal_disc_but_not_its_point() {
        // Overlaps the disc (centres 0.14 m apart, radii 0.15 + 0.07), 0.07 m from the point.
        let s = field(8, &circle(0.9, 1.04, 0.07)).unwrap();
        let cap = s.goal_capacity().unwrap();
        assert!(cap.free_area_m2 < 0.9 * cap.disc_area_m2, "{cap:?}");
        assert!(cap.robots >= 8, "{cap:?}");
        // Covering the point, or within a robot radius of it: refused, naming the obstacle.
        for c in [circle(0.92, 0.9, 0.05), circle(0.9, 0.97, 0.05)] {
            match field(8, &c) {
                Err(SimError::Scenario { file, key, message }) => {
                    assert_eq!((file.as_str(), key.as_str()), ("t.toml", "obstacles[0]"));
                    assert!(message.contains("goal point"), "{message}");
                }
                other => panic!("expected a refusal, got {other:?}"),
            }
        }
    }

    #[test]
    fn the_paper_goal_disc_holds_8_16_24_robots_but_not_40() {
        for n in [8, 16, 24] {
            field(n, "").unwrap_or_else(|e| panic!("{n}: {e}"));
        }
        let cap = field(8, "").unwrap().goal_capacity().unwrap();
        assert_eq!(cap.robots, 30, "{cap:?}");
        let mut s = field(8, "").unwrap();
        s.robots.count = 40;
        match s.validate("forty.toml") {
            Err(SimError::Scenario { file, key, message }) => {
                assert_eq!((file.as_str(), key.as_str()), ("forty.toml", "goal.radius"));
                assert!(
                    message.contains("robots.count = 40") && message.contains("holds at most 30"),
                    "{message}"
                );
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
        // The radius the message asks for is enough.
        s.goal.radius = min_goal_radius(40);
        s.validate("forty.toml").unwrap();
    }

    #[test]
    fn obstacles_and_walls_shrink_the_capacity() {
        // A goal point 0.05 m from the field's corner: about a third of the disc is inside.
        let mut s = field(12, "").unwrap();
        s.goal.point = [1.45, 1.45];
        let cap = s.goal_capacity().unwrap();
        assert!(cap.robots < 12, "{cap:?}");
        let e = s.validate("corner.toml").unwrap_err().to_string();
        assert!(e.contains("corner.toml") && e.contains("goal.radius"), "{e}");
        // Two boxes 0.05 m apart over the goal disc leave the point free (0.025 m from each)
        // and a 5 mm strip of centre positions: room for one robot.
        let mut s = field(8, "").unwrap();
        for y in [1.0, 0.8] {
            s.obstacles.push(Obstacle::Box { centre: [0.9, y], size: [0.4, 0.15], angle_deg: 0.0 });
        }
        let cap = s.goal_capacity().unwrap();
        assert_eq!(cap.robots, 1, "{cap:?}");
        assert!(s.validate("big.toml").is_err());
    }
}
