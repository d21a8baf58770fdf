//! Scenario files: the field, the start area, the goal, the robots and the obstacles.
//!
//! A scenario is a TOML file with the schema below. Every table rejects unknown keys, so a
//! typo is an error rather than a silent default. Lengths are in metres, times in seconds,
//! speeds in m/s, angles in degrees (`angle_deg`), and the frame is the paper's: origin at the
//! field's lower-left corner, x to the right (towards the goal), y up.
//!
//! ```toml
//! name = "barricade"                 # required
//! description = "…"                  # optional
//! time_limit = 100.0                 # s, default 100 (paper)
//!
//! [field]                            # required: the walled area [0, width] × [0, height]
//! width = 0.9
//! height = 0.9
//!
//! [start]                            # required: the start rectangle (lime green square)
//! min = [0.05, 0.35]
//! max = [0.25, 0.55]
//!
//! [goal]                             # required
//! point = [0.75, 0.45]
//! radius = 0.15                      # m, default 0.15 (paper)
//! speed_threshold = 0.1              # m/s, default 0.1 (paper)
//!
//! [robots]                           # optional
//! count = 8                          # default 8 (paper)
//! profile = "ideal"                  # "ideal" or "toio"; the command line may override it
//! min_spacing = 0.05                 # m, centre-to-centre at placement, default 0.05
//! edge_margin = 0.0225               # m, centre to start-area edge, default 0.0225
//! compensate = true                  # latency compensation; default: the profile's (true)
//! nominal_latency = 0.15             # s, the compensator's latency; default: the profile's
//!
//! [physics]                          # optional; see PhysicsParams for every default
//! friction = 0.5
//!
//! [generated]                        # optional: written by `sph-swarm fields generate`
//! family = "walls"                   #   walls, pockets, forest, maze, mixed
//! seed = 123                         #   the generator seed (file `walls-000123.toml`)
//! generator_version = 1              #   fieldgen::GENERATOR_VERSION that wrote it
//! needs_retreat = true               #   the start-centre→goal line meets an obstacle
//! shortest_path_m = 0.8123           #   C-space shortest path, start centre → goal disc, m
//! [generated.params]                 #   the draw (free keys per family; docs/fields.md)
//! walls = 2
//!
//! [[obstacles]]                      # any number, each one of:
//! type = "circle"                    #   centre, radius
//! centre = [0.45, 0.45]
//! radius = 0.12
//! [[obstacles]]
//! type = "box"                       #   centre, size = [w, h], angle_deg (default 0)
//! centre = [0.45, 0.45]
//! size = [0.02, 0.5]
//! [[obstacles]]
//! type = "polygon"                   #   convex, ≥ 3 points, either winding
//! points = [[0.4, 0.1], [0.5, 0.1], [0.45, 0.2]]
//! [[obstacles]]
//! type = "chain"                     #   segments of a polyline, each a box `thickness` wide
//! points = [[0.3, 0.7], [0.6, 0.7], [0.6, 0.2]]
//! thickness = 0.02
//! closed = false
//!
//! [controllers.sph-obs]              # optional overrides, merged over the controller defaults
//! h = 0.25
//!
//! [formation]                        # optional: form a shape (docs/formation.md)
//! assignment = "dynamic"             #   "dynamic" (default), "hungarian" or "fixed"
//! tolerance = 0.0225                 #   m, occupied within this; default the robot radius
//! success_fraction = 0.95            #   of the reachable targets; default 0.95
//! blocked_targets = "relocate"       #   "relocate" (default) or "keep": a target the swarm
//!                                    #   finds blocked moves to a free place
//! [formation.shape]                  #   one of:
//! type = "polygon"                   #   a filled simple polygon, hexagonal lattice
//! points = [[0.6, 0.3], [0.8, 0.3], [0.8, 0.6], [0.6, 0.6]]
//! # type = "outline", points = [...], closed = true   evenly along a polyline
//! # type = "points", points = [...]                   one target per robot
//! ```
//!
//! Validation ([`Scenario::validate`], `scenario/validate.rs`; all errors name the file, the
//! key and what was expected): positive sizes and radii, a start rectangle and goal inside the
//! field, no obstacle overlapping the start rectangle, a start rectangle big enough for the
//! robots, and a goal that can hold them: obstacles may overlap the goal disc, but the goal
//! point must be at least [`ROBOT_RADIUS`] from every obstacle and from the field's edges, and
//! the free part of the disc must hold `robots.count` robots by the packing rule of
//! [`GoalCapacity`] (an empty 0.15 m disc holds 30). With `[formation]` the goal disc is not
//! the goal, so its capacity is not checked; the shape is instead (targets inside the field,
//! at least a robot diameter apart, one per robot, at most
//! [`MAX_FORMATION_ROBOTS`](crate::formation::MAX_FORMATION_ROBOTS) robots, and at least one
//! reachable target; a target inside an obstacle is *unreachable*, see
//! [`crate::formation::FormationTargets`]).
//!
//! The module's parts: this file (the [`Scenario`] type and its loaders), `schema.rs` (the
//! tables of the schema above), `builtins.rs` (the built-in scenarios), [`overrides`] (merging
//! `[controllers.<name>]` tables and keyword parameters over defaults) and `validate.rs`
//! (the rules above and the goal capacity).

use std::collections::BTreeMap;
use std::path::Path;

use rapier2d::math::Pose;
use rapier2d::parry::shape::SharedShape;
use serde::{Deserialize, Serialize};
use sph_core::math::Real;

use crate::error::SimError;

mod builtins;
pub mod overrides;
mod schema;
mod validate;

pub use builtins::{BUILTIN_NAMES, FORMATION_FIELDS, LARGE_NAMES, TABLE_I_FIELDS};
pub use overrides::merge_overrides;
pub use schema::{
    Assignment, BlockedTargets, Field, Formation, Generated, Goal, Obstacle, PhysicsParams, ROBOT_RADIUS,
    Robots, Shape, StartArea,
};
pub use validate::{GOAL_PACKING_DENSITY, GOAL_PACKING_SAFETY, GoalCapacity, min_goal_radius};

/// A scenario: field, start area, goal, robots, physics and obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (`barricade`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The walled field.
    pub field: Field,
    /// Where robots start.
    pub start: StartArea,
    /// Where robots go, and the success test.
    pub goal: Goal,
    /// How many robots, and which model.
    #[serde(default)]
    pub robots: Robots,
    /// Trial time limit, s (paper: 100 s).
    #[serde(default = "default_time_limit")]
    pub time_limit: Real,
    /// Contact and integration parameters.
    #[serde(default)]
    pub physics: PhysicsParams,
    /// Fixed obstacles (unknown to every controller).
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// Per-controller parameter overrides, keyed by controller name (`sph-obs`, `rvo`, …);
    /// each table is merged over that controller's defaults.
    #[serde(default)]
    pub controllers: BTreeMap<String, toml::Table>,
    /// Provenance of a generated field (`[generated]`); `None` in hand-written files.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generated: Option<Generated>,
    /// A shape to form instead of the goal disc (`[formation]`, docs/formation.md); `None`:
    /// navigation to the goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<Formation>,
}

fn default_time_limit() -> Real {
    100.0
}

impl Scenario {
    /// Parse and validate a scenario from TOML text. `origin` names the file in errors.
    ///
    /// # Errors
    /// [`SimError::Scenario`] naming `origin`, the key and what was expected.
    ///
    /// # Example
    /// ```
    /// let text = r#"
    ///     name = "empty"
    ///     field = { width = 0.9, height = 0.9 }
    ///     start = { min = [0.05, 0.35], max = [0.25, 0.55] }
    ///     goal = { point = [0.75, 0.45] }
    /// "#;
    /// let s = sph_sim::Scenario::from_toml_str(text, "empty.toml").unwrap();
    /// assert_eq!(s.robots.count, 8);
    /// assert_eq!(s.goal.radius, 0.15);
    ///
    /// let err = sph_sim::Scenario::from_toml_str(&text.replace("point", "pont"), "bad.toml");
    /// assert!(err.unwrap_err().to_string().contains("bad.toml"));
    /// ```
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, SimError> {
        let de = toml::Deserializer::parse(text).map_err(|e| toml_error(origin, "<root>", text, &e))?;
        let scenario: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let key = if path.is_empty() || path == "." { "<root>".to_owned() } else { path };
            // toml's span here points at the enclosing table, not the key: leave it out.
            toml_error(origin, &key, "", e.inner())
        })?;
        scenario.validate(origin)?;
        Ok(scenario)
    }

    /// Read and validate a scenario file.
    ///
    /// # Errors
    /// [`SimError::Io`] if the file cannot be read, else as [`Scenario::from_toml_str`].
    pub fn from_file(path: &Path) -> Result<Scenario, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// A built-in name, or else a path to a `.toml` file.
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`] when `name_or_path` is neither, else as
    /// [`Scenario::from_file`].
    pub fn load(name_or_path: &str) -> Result<Scenario, SimError> {
        if BUILTIN_NAMES.contains(&name_or_path) || LARGE_NAMES.contains(&name_or_path) {
            return Scenario::builtin(name_or_path);
        }
        let path = Path::new(name_or_path);
        if path.exists() {
            Scenario::from_file(path)
        } else {
            Err(SimError::UnknownScenario(name_or_path.to_owned()))
        }
    }

    /// The obstacles as physics shapes with their poses, in file order, flattened.
    ///
    /// # Errors
    /// Never for a validated scenario.
    pub fn obstacle_shapes(&self) -> Result<Vec<(usize, Pose, SharedShape)>, SimError> {
        let mut out = Vec::new();
        for (k, o) in self.obstacles.iter().enumerate() {
            let shapes =
                o.shapes().map_err(|m| SimError::scenario(&self.name, format!("obstacles[{k}]"), m))?;
            out.extend(shapes.into_iter().map(|(p, s)| (k, p, s)));
        }
        Ok(out)
    }

    /// The per-controller override table for `controller` (empty when none).
    pub fn controller_overrides(&self, controller: &str) -> Option<&toml::Table> {
        self.controllers.get(controller)
    }
}

fn toml_error(origin: &str, key: &str, text: &str, e: &toml::de::Error) -> SimError {
    let at = e
        .span()
        .filter(|_| !text.is_empty())
        .map(|s| {
            let before = text.get(..s.start.min(text.len())).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let col = before.rfind('\n').map_or(before.len(), |i| before.len() - i - 1) + 1;
            format!(" (line {line}, column {col})")
        })
        .unwrap_or_default();
    SimError::scenario(origin, key, format!("{}{at}", e.message().trim()))
}
