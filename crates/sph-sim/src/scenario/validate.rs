//! Validation of a scenario: every rule of the schema, each error naming the file, the key
//! and what was expected.

use rapier2d::math::Pose;
use rapier2d::parry::query;
use rapier2d::parry::shape::{Ball, Cuboid};
use sph_core::Real;

use super::{Obstacle, Scenario, convex_ccw};
use crate::convert::vec_from_array;
use crate::error::SimError;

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
        let hex_capacity = ((uw / s).floor() as usize + 1) * ((uh / (s * 0.866_025_4)).floor() as usize + 1);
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
        let goal_shape = Ball::new(self.goal.radius);
        let goal_pose = Pose::from_translation(vec_from_array(self.goal.point));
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
                if hits(&goal_pose, &goal_shape) {
                    return err(
                        &format!("obstacles[{k}]"),
                        format!(
                            "expected obstacles clear of the goal disc (centre {:?}, radius {} m), but this one overlaps it",
                            self.goal.point, self.goal.radius
                        ),
                    );
                }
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
        Ok(())
    }
}

fn controller_names() -> String {
    sph_core::registry::ControllerKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
}

fn finite_point(origin: &str, key: &str, p: [Real; 2]) -> Result<(), SimError> {
    if p[0].is_finite() && p[1].is_finite() {
        Ok(())
    } else {
        Err(SimError::scenario(origin, key, format!("expected a finite point [x, y] in m, got {p:?}")))
    }
}
