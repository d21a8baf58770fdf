//! The built-in scenarios: the TOML files of `scenarios/`, compiled in so that they load from
//! any directory.

use super::Scenario;
use crate::error::SimError;

/// Names of the built-in scenarios, in the order of the paper (Table I fields, then the
/// real-robot fields of Table II, then variants: the doorway, and Entry, Dense pillar and Pocket
/// maze with 16 and 24 robots), then the formation fields of `scenarios/formation/` and an
/// 8-robot formation under the toio profile.
pub const BUILTIN_NAMES: &[&str] = &[
    "entry",
    "dense_pillar",
    "barricade",
    "pocket_maze",
    "real_dense_pillar",
    "real_pocket_maze",
    "entry_doorway",
    "entry_16",
    "entry_24",
    "dense_pillar_16",
    "dense_pillar_24",
    "pocket_maze_16",
    "pocket_maze_24",
    "formation_ring_pillar",
    "formation_letter_barricade",
    "formation_square_pocket",
    "formation_line_pillars",
    "formation_square_blocked",
    "formation_text_hi",
    "formation_toio_8",
];

/// Names of the built-in large-swarm fields of `scenarios/large/` (docs/scale.md §6): Dense
/// pillar and Pocket maze scaled up, and a plaza with columns and a narrow exit, each with
/// 1,000 and 10,000 robots. Apart from [`BUILTIN_NAMES`], so that the commands and tests that
/// walk the paper-sized fields (`table`, the solvability and file checks) do not take them.
pub const LARGE_NAMES: &[&str] = &[
    "dense_pillar_1000",
    "pocket_maze_1000",
    "plaza_1000",
    "dense_pillar_10000",
    "pocket_maze_10000",
    "plaza_10000",
];

const LARGE_SOURCES: &[(&str, &str)] = &[
    ("dense_pillar_1000", include_str!("../../../../scenarios/large/dense_pillar_1000.toml")),
    ("pocket_maze_1000", include_str!("../../../../scenarios/large/pocket_maze_1000.toml")),
    ("plaza_1000", include_str!("../../../../scenarios/large/plaza_1000.toml")),
    ("dense_pillar_10000", include_str!("../../../../scenarios/large/dense_pillar_10000.toml")),
    ("pocket_maze_10000", include_str!("../../../../scenarios/large/pocket_maze_10000.toml")),
    ("plaza_10000", include_str!("../../../../scenarios/large/plaza_10000.toml")),
];

/// The four simulated fields of the paper's Table I, in its column order.
pub const TABLE_I_FIELDS: &[&str] = &["entry", "dense_pillar", "barricade", "pocket_maze"];

/// The formation fields (`scenarios/formation/`, docs/formation.md): `table --set formation`.
pub const FORMATION_FIELDS: &[&str] = &[
    "formation_ring_pillar",
    "formation_letter_barricade",
    "formation_square_pocket",
    "formation_line_pillars",
    "formation_square_blocked",
    "formation_text_hi",
];

const BUILTIN_SOURCES: &[(&str, &str)] = &[
    ("entry", include_str!("../../../../scenarios/entry.toml")),
    ("dense_pillar", include_str!("../../../../scenarios/dense_pillar.toml")),
    ("barricade", include_str!("../../../../scenarios/barricade.toml")),
    ("pocket_maze", include_str!("../../../../scenarios/pocket_maze.toml")),
    ("real_dense_pillar", include_str!("../../../../scenarios/real_dense_pillar.toml")),
    ("real_pocket_maze", include_str!("../../../../scenarios/real_pocket_maze.toml")),
    ("entry_doorway", include_str!("../../../../scenarios/entry_doorway.toml")),
    ("entry_16", include_str!("../../../../scenarios/entry_16.toml")),
    ("entry_24", include_str!("../../../../scenarios/entry_24.toml")),
    ("dense_pillar_16", include_str!("../../../../scenarios/dense_pillar_16.toml")),
    ("dense_pillar_24", include_str!("../../../../scenarios/dense_pillar_24.toml")),
    ("pocket_maze_16", include_str!("../../../../scenarios/pocket_maze_16.toml")),
    ("pocket_maze_24", include_str!("../../../../scenarios/pocket_maze_24.toml")),
    ("formation_ring_pillar", include_str!("../../../../scenarios/formation/formation_ring_pillar.toml")),
    (
        "formation_letter_barricade",
        include_str!("../../../../scenarios/formation/formation_letter_barricade.toml"),
    ),
    ("formation_square_pocket", include_str!("../../../../scenarios/formation/formation_square_pocket.toml")),
    ("formation_line_pillars", include_str!("../../../../scenarios/formation/formation_line_pillars.toml")),
    (
        "formation_square_blocked",
        include_str!("../../../../scenarios/formation/formation_square_blocked.toml"),
    ),
    ("formation_text_hi", include_str!("../../../../scenarios/formation/formation_text_hi.toml")),
    ("formation_toio_8", include_str!("../../../../scenarios/formation/formation_toio_8.toml")),
];

impl Scenario {
    /// A built-in scenario by name (see [`BUILTIN_NAMES`] and [`LARGE_NAMES`]); works from
    /// any directory.
    ///
    /// # Errors
    /// [`SimError::UnknownScenario`] for an unknown name.
    pub fn builtin(name: &str) -> Result<Scenario, SimError> {
        let (_, text) = BUILTIN_SOURCES
            .iter()
            .chain(LARGE_SOURCES)
            .find(|(n, _)| *n == name)
            .ok_or_else(|| SimError::UnknownScenario(name.to_owned()))?;
        Scenario::from_toml_str(text, &format!("<built-in {name}>"))
    }

    /// The TOML source of a built-in scenario.
    pub fn builtin_source(name: &str) -> Option<&'static str> {
        BUILTIN_SOURCES.iter().chain(LARGE_SOURCES).find(|(n, _)| *n == name).map(|(_, t)| *t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_matches_its_name() {
        for name in BUILTIN_NAMES {
            let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.name, *name);
        }
        assert!(matches!(Scenario::builtin("nope"), Err(SimError::UnknownScenario(_))));
    }

    /// Each large field is its file of `scenarios/large/`, validates (start area and goal
    /// disc hold the swarm), and has the robot count its name says.
    #[test]
    fn every_large_field_is_its_file_and_holds_its_swarm() {
        assert_eq!(LARGE_NAMES.len(), LARGE_SOURCES.len());
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/large");
        for name in LARGE_NAMES {
            let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.name, *name);
            let count: usize = name.rsplit('_').next().and_then(|c| c.parse().ok()).unwrap_or(0);
            assert_eq!(s.robots.count, count, "{name}");
            assert!(s.goal_capacity().unwrap().robots >= count, "{name}");
            let file =
                Scenario::from_file(&dir.join(format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(file, s, "{name}: built-in differs from its file");
            assert!(Scenario::load(name).is_ok(), "{name}: not found by name");
        }
    }
}
