//! Generated fields: random scenarios in five families, each checked valid and solvable.
//!
//! `sph-swarm fields generate --family F --count N --seed S --out DIR` is a thin layer over
//! [`generate_set`] and [`write::write_all`]. Field `i` of a call is drawn by family
//! `F` (for `all`: `Family::ALL[i % 5]`) with generator seed `S + i`, and is a pure function of
//! (family, seed, [`GENERATOR_VERSION`]): the same pair gives the same file byte for byte,
//! whichever call drew it. Its name and file name carry both (`walls-000123`,
//! `walls-000123.toml`), so seed bands are reproducible (docs/fields.md: 0–199 develop,
//! 10000–10199 held out).
//!
//! - [`families`]: the layout every family shares and the five families, each with its
//!   parameters, units, ranges and reasons.
//! - [`search`]: the configuration-space search ([`shortest_path`], [`needs_retreat`]), which
//!   works on any scenario.
//! - [`write`](mod@write): the TOML text and atomic writing.
//!
//! A draw is accepted when the scenario it makes passes [`Scenario::validate`] and the search
//! finds a path from the start area's centre into the goal disc; otherwise the generator draws
//! again from the next stream of the same seed (`attempt` 1, 2, … up to [`MAX_ATTEMPTS`]), so
//! rejection is deterministic too. The written text is read back and must equal the scenario.

pub mod families;
pub mod search;
pub mod write;

use rayon::prelude::*;
use sph_core::math::Real;
use sph_core::rng::SplitMix64;

pub use families::{Family, FamilySet, goal_radius_for, start_size_for};
pub use search::{Path, SearchOptions, find_path, needs_retreat, shortest_path};

use crate::error::SimError;
use crate::scenario::{Field, Generated, Goal, Robots, Scenario, StartArea};

/// Version of the generator, written into every file (`generated.generator_version`). Bump it
/// whenever a change makes some (family, seed) draw a different field.
pub const GENERATOR_VERSION: u32 = 1;

/// Draws per field before the generator gives up (a family whose draws are mostly unsolvable
/// is a bug, not bad luck).
pub const MAX_ATTEMPTS: u32 = 200;

/// Speed for the time limit, m/s: the paper's V_max.
pub const V_MAX: f64 = 0.2;

/// One generated field.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratedField {
    /// Its family.
    pub family: Family,
    /// Its generator seed.
    pub seed: u64,
    /// The file name, `<family>-<seed, 6 digits>.toml`.
    pub file_name: String,
    /// The TOML text.
    pub text: String,
    /// The scenario the text parses to (with `generated` set).
    pub scenario: Scenario,
    /// Draws it took (1 = the first was accepted).
    pub attempts: u32,
}

/// The name of field `seed` of `family`: `walls-000123`.
pub fn field_name(family: Family, seed: u64) -> String {
    format!("{}-{seed:06}", family.name())
}

/// The random stream of one draw.
fn stream(family: Family, seed: u64, attempt: u32) -> SplitMix64 {
    let a = SplitMix64::new(seed).next_u64();
    let b = a ^ family.salt() ^ u64::from(attempt).wrapping_mul(0xD1B5_4A32_D192_ED03);
    SplitMix64::new(SplitMix64::new(b).next_u64())
}

/// Time limit of a generated field, s: the paper's 100 s, or 25 × the shortest-path time at
/// [`V_MAX`] rounded up to 10 s when that is longer (the paper's Pocket maze: 100 s for a
/// 0.86 m detour, 23 × its 4.3 s).
pub fn time_limit_for(shortest_path_m: f64) -> Real {
    let t = (25.0 * shortest_path_m / V_MAX / 10.0).ceil() * 10.0;
    t.max(100.0) as Real
}

/// Draw the field of `family` for generator seed `seed`.
///
/// # Errors
/// [`SimError::FieldGen`] for a seed above `i64::MAX` (TOML integers are signed) or when no
/// draw in [`MAX_ATTEMPTS`] is valid and solvable; other errors are generator bugs (a text
/// that does not read back), reported rather than hidden.
pub fn generate(family: Family, seed: u64) -> Result<GeneratedField, SimError> {
    if seed > i64::MAX as u64 {
        return Err(SimError::FieldGen(format!(
            "seed {seed} is above {} (TOML integers are signed)",
            i64::MAX
        )));
    }
    let name = field_name(family, seed);
    let file_name = format!("{name}.toml");
    for attempt in 0..MAX_ATTEMPTS {
        let mut rng = stream(family, seed, attempt);
        let draft = family.draw(&mut rng);
        let l = &draft.layout;
        let mut s = Scenario {
            name: name.clone(),
            description: format!(
                "Generated {} field (seed {seed}): {}, {} robots, heading {}",
                family.name(),
                draft.summary,
                l.count,
                l.direction
            ),
            field: Field { width: l.width, height: l.height, wall_thickness: 0.05 },
            start: StartArea { min: l.start_min, max: l.start_max },
            goal: Goal { point: l.goal, radius: l.goal_radius, speed_threshold: 0.1 },
            robots: Robots { count: l.count, ..Robots::default() },
            time_limit: 100.0,
            physics: Default::default(),
            obstacles: draft.obstacles,
            controllers: Default::default(),
            generated: None,
            formation: None,
        };
        if s.validate(&file_name).is_err() {
            continue;
        }
        let Some(path) = find_path(&s, &SearchOptions::default())? else { continue };
        let length = (path.length_m * 1e4).round() / 1e4;
        s.time_limit = time_limit_for(length);
        let mut params = draft.params;
        params.insert("attempt".into(), toml::Value::Integer(i64::from(attempt)));
        s.generated = Some(Generated {
            family: family.name().to_owned(),
            seed,
            generator_version: GENERATOR_VERSION,
            needs_retreat: needs_retreat(&s)?,
            shortest_path_m: length,
            params,
        });
        let text = write::to_toml(&s)?;
        let back = Scenario::from_toml_str(&text, &file_name)?;
        if back != s {
            return Err(SimError::FieldGen(format!(
                "{file_name}: the written text does not read back to the field"
            )));
        }
        return Ok(GeneratedField { family, seed, file_name, text, scenario: back, attempts: attempt + 1 });
    }
    Err(SimError::FieldGen(format!("{name}: no valid and solvable field in {MAX_ATTEMPTS} draws")))
}

/// Fields `0..count` of a call: field `i` from `families.family_of(i)` with seed `seed + i`,
/// drawn in parallel (rayon), returned in order.
///
/// # Errors
/// [`SimError::FieldGen`] for `count` 0 or seeds past `i64::MAX`, else the first error of
/// [`generate`].
pub fn generate_set(families: FamilySet, count: usize, seed: u64) -> Result<Vec<GeneratedField>, SimError> {
    if count == 0 {
        return Err(SimError::FieldGen("expected a count of at least 1 field, got 0".to_owned()));
    }
    if seed.checked_add(count as u64 - 1).is_none_or(|last| last > i64::MAX as u64) {
        return Err(SimError::FieldGen(format!(
            "seeds {seed} to {seed} + {} go past {} (TOML integers are signed)",
            count - 1,
            i64::MAX
        )));
    }
    (0..count).into_par_iter().map(|i| generate(families.family_of(i), seed + i as u64)).collect()
}
